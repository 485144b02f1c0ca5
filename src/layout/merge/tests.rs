use super::*;

fn segment(view: usize, region: usize, extent: (f64, f64)) -> SegmentSteps {
    let ends = [DVec2::new(extent.0, 2.0), DVec2::new(extent.1, 2.0)];
    SegmentSteps {
        region: RegionRef { view, region },
        wall: region,
        projected: ends,
        rotated: ends,
        orientation: Orientation::AlongX,
        direction: DVec2::X,
        position: 2.0,
        extent,
        snapped: ends,
        cluster: usize::MAX,
    }
}

/// A wall of the other class (along z) at `x`, over `z` from `z.0` to `z.1`.
fn across(view: usize, x: f64, z: (f64, f64)) -> SegmentSteps {
    let mut wall = segment(view, 0, z);
    wall.orientation = Orientation::AlongZ;
    wall.direction = DVec2::Y;
    wall.snapped = [DVec2::new(x, z.0), DVec2::new(x, z.1)];
    wall.position = x;
    wall
}

#[test]
fn global_cut_beats_greedy_order_on_a_conflict() {
    // A and C: one view, 1 m apart on one line, with a wall of the other class
    // crossing between them (two walls). B, another view, touches A by 5 cm and
    // overlaps C by 50 cm: it belongs with C.
    let crossing_wall = across(2, 1.5, (1.0, 3.0));
    let segments = vec![
        segment(0, 0, (0.0, 1.0)),
        segment(1, 0, (0.95, 2.5)),
        segment(0, 1, (2.0, 3.0)),
        crossing_wall,
    ];
    let t = Thresholds::metric();
    let check = Compatibility {
        segments: &segments,
        thresholds: &t,
        gaps: None,
    };
    let greedy = greedy(&check);
    let global = global(&check);
    // Greedy (by position, ties by index): B joins A first, C is left alone.
    assert_eq!(greedy[0], greedy[1]);
    assert_ne!(greedy[1], greedy[2]);
    // The minimum cut separates A, the weaker link.
    assert_ne!(global[0], global[1]);
    assert_eq!(global[1], global[2]);
    // Same view, not touching, the gap crossed: never together.
    assert_ne!(global[0], global[2]);
}

#[test]
fn one_view_seeing_one_wall_as_two_regions_gives_one_wall() {
    // One view, two regions 1 m apart on one line, nothing crossing between them.
    let segments = vec![segment(0, 0, (0.0, 1.0)), segment(0, 1, (2.0, 3.0))];
    let t = Thresholds::metric();
    let check = |segments: &[SegmentSteps]| {
        let check = Compatibility {
            segments,
            thresholds: &t,
            gaps: None,
        };
        [greedy(&check), global(&check)]
    };
    for clusters in check(&segments) {
        assert_eq!(clusters[0], clusters[1]);
    }
    // 15 cm apart across the line (a niche, a pillar): still two.
    let mut apart = segments.clone();
    apart[1].position = 2.15;
    for clusters in check(&apart) {
        assert_ne!(clusters[0], clusters[1]);
    }
}

#[test]
fn a_wall_at_a_short_pieces_far_end_is_its_corner_not_a_wall_between() {
    // A (view 0) and a short piece B (view 1, 6 cm long) on one line, 1 m apart; a
    // wall of the other class meets the line at B's far end (the room's corner).
    let mut segments = vec![
        segment(0, 0, (0.0, 1.0)),
        segment(1, 0, (2.0, 2.06)),
        across(2, 2.06, (2.0, 4.0)),
    ];
    let t = Thresholds::metric();
    let clusters = |segments: &[SegmentSteps]| {
        let check = Compatibility {
            segments,
            thresholds: &t,
            gaps: None,
        };
        greedy(&check)
    };
    let together = clusters(&segments);
    assert_eq!(together[0], together[1]);
    // The same wall meeting the line inside the gap stands between them.
    segments[2] = across(2, 1.9, (2.0, 4.0));
    let apart = clusters(&segments);
    assert_ne!(apart[0], apart[1]);
}

#[test]
fn angle_folding() {
    assert!((fold_line(std::f64::consts::PI * 0.75) + std::f64::consts::PI * 0.25).abs() < 1e-12);
    let mean = circular_mean(
        &[(44f64.to_radians(), 1.0), ((-44f64).to_radians(), 1.0)],
        4.0,
    )
    .unwrap();
    // 44° and −44° are 2° either side of the 45° diagonal in 4θ space.
    assert!(
        (mean.abs() - 45f64.to_radians()).abs() < 1e-9,
        "{}",
        mean.to_degrees()
    );
}

/// A floor fit of view `view`, `offset` below the origin, from a box or not.
fn floor_fit(view: usize, offset: f64, outside_boxes: bool) -> FittedPlane {
    FittedPlane {
        region: RegionRef { view, region: 0 },
        kind: crate::model::PlaneKind::Floor,
        plane: Plane {
            normal: DVec3::Y,
            offset,
        },
        inliers: 100,
        weight: 100.0,
        centroid: DVec3::new(0.0, -offset, 0.0),
        rms: 0.0,
        outside_boxes,
    }
}

#[test]
fn a_floor_no_box_took_is_fused_only_where_no_box_gave_one() {
    let boxed = floor_fit(0, 1.5, false);
    let unboxed = floor_fit(1, 1.2, true);
    // A box's floor in one photo: the plane no box took in another is not fused with it.
    let kept = boxed_first(vec![&boxed, &unboxed]);
    assert_eq!(kept.len(), 1);
    assert_eq!(kept[0].region.view, 0);
    let floor = fuse(&kept, DVec3::Y).unwrap();
    assert!((floor.offset - 1.5).abs() < 1e-12, "{floor:?}");
    // No box gave a floor (merged into a wall's box in the one photo that shows it):
    // the pointmap's floor is the room's.
    let kept = boxed_first(vec![&unboxed]);
    assert_eq!(kept.len(), 1);
    let floor = fuse(&kept, DVec3::Y).unwrap();
    assert!((floor.offset - 1.2).abs() < 1e-12, "{floor:?}");
}
