use super::*;

#[test]
fn crossing_segments_are_told_from_parallel_and_distant_ones() {
    let (a, b) = (DVec2::new(0.0, -1.0), DVec2::new(0.0, 1.0));
    let at = crossing_parameter(DVec2::new(-1.0, 0.0), DVec2::new(3.0, 0.0), a, b);
    assert!(at.is_some_and(|t| (t - 0.25).abs() < 1e-12), "{at:?}");
    assert_eq!(
        crossing_parameter(DVec2::new(-1.0, 2.0), DVec2::new(1.0, 2.0), a, b),
        None
    );
    assert_eq!(
        crossing_parameter(DVec2::new(0.5, -1.0), DVec2::new(0.5, 1.0), a, b),
        None
    );
}

/// A face from `a` to `b` facing `towards` (a point on its front side), seen by `view`.
fn face(view: usize, a: (f64, f64), b: (f64, f64), towards: (f64, f64)) -> (WallRef, Face) {
    let (a, b, towards) = (DVec2::from(a), DVec2::from(b), DVec2::from(towards));
    let direction = (b - a).normalize();
    let mut normal = direction.perp();
    if normal.dot(towards - a) < 0.0 {
        normal = -normal;
    }
    (
        WallRef { view, wall: 0 },
        Face {
            ends: [a, b],
            direction,
            normal,
        },
    )
}

#[test]
fn a_walk_tells_a_partition_from_a_notch_and_a_corner() {
    let cos_parallel = 10f64.to_radians().cos();
    let (p, q) = (DVec2::new(-2.0, 0.0), DVec2::new(2.0, 0.0));
    // Two faces of one wall 0.2 apart between the cameras: two rooms.
    let partition = [
        face(0, (-0.1, -2.0), (-0.1, 2.0), (-2.0, 0.0)),
        face(1, (0.1, -2.0), (0.1, 2.0), (2.0, 0.0)),
    ];
    assert!(matches!(
        walk(p, q, &partition, 0.2, 0.4, cos_parallel),
        Err(Barrier::Partition(passage)) if (passage.gap - 0.2).abs() < 1e-9
    ));
    // The two walls of a U's notch, 2 m apart: one room, through its notch.
    let notch = [
        face(0, (-1.0, -2.0), (-1.0, 2.0), (-2.0, 0.0)),
        face(1, (1.0, -2.0), (1.0, 2.0), (2.0, 0.0)),
    ];
    let passages = walk(p, q, &notch, 0.2, 0.4, cos_parallel).unwrap();
    assert_eq!(passages.len(), 1);
    assert!((passages[0].gap - 2.0).abs() < 1e-9);
    // An L's outer corner cut close: two perpendicular walls 0.2 apart along the walk.
    let corner = [
        face(0, (-0.1, -2.0), (-0.1, 0.05), (-2.0, 0.0)),
        face(1, (-0.1, 0.05), (2.0, 0.05), (2.0, 1.0)),
    ];
    let (p2, q2) = (DVec2::new(-2.0, -0.5), DVec2::new(1.0, 1.0));
    assert!(walk(p2, q2, &corner, 0.05, 0.4, cos_parallel).is_ok());
    // Leaving through a wall with nothing seen behind it.
    let lone = [face(0, (0.0, -2.0), (0.0, 2.0), (-2.0, 0.0))];
    assert!(matches!(
        walk(p, q, &lone, 0.2, 0.4, cos_parallel),
        Err(Barrier::WallWithNothingBehind(_))
    ));
    // Nothing between: one room.
    assert_eq!(walk(p, q, &[], 0.2, 0.4, cos_parallel).unwrap(), Vec::new());
}

#[test]
fn floors_sharing_a_fifth_of_the_smaller_are_one_floor() {
    let a: Vec<(i64, i64)> = (0..100).map(|x| (x, 0)).collect();
    let b: Vec<(i64, i64)> = (80..200).map(|x| (x, 0)).collect();
    assert_eq!(shared_floor(&a, &b), Some(20)); // 20 of 100
    let c: Vec<(i64, i64)> = (90..200).map(|x| (x, 0)).collect();
    assert_eq!(shared_floor(&a, &c), None); // 10 of 100
    assert_eq!(shared_floor(&a, &[]), None);
    // A fifth of a small floor, but too few cells: a strip along a partition wall.
    let small: Vec<(i64, i64)> = (0..20).map(|x| (x, 0)).collect();
    let strip: Vec<(i64, i64)> = (15..60).map(|x| (x, 0)).collect();
    assert_eq!(shared_floor(&small, &strip), None); // 5 of 20
}
