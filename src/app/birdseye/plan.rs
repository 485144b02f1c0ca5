//! The plan's geometry, with no drawing: hit tests, snapping, and a drag turned into an
//! edit (pure functions, unit-tested in `tests.rs`).

use super::*;

pub(super) fn distance_to_segment(p: egui::Pos2, a: egui::Pos2, b: egui::Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-9)).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

pub(super) fn normal_of(w: &WallGeometry) -> DVec2 {
    DVec2::new(-w.direction.y, w.direction.x)
}

pub(super) fn mid(w: &WallGeometry) -> DVec2 {
    let [a, b] = w.ends();
    (a + b) / 2.0
}

/// A length with its unit: metres when the layout is metric, else run units.
pub fn format_length(length: f64, metres_per_unit: Option<f64>) -> String {
    match metres_per_unit {
        Some(m) => format!("{:.2} m", length * m),
        None => format!("{length:.2} u"),
    }
}

/// Where the turn handle of a wall sits: off its midpoint along the normal, `reach`
/// layout units away.
pub(super) fn turn_handle(w: &WallGeometry, reach: f64) -> DVec2 {
    mid(w) + normal_of(w) * reach
}

/// What the pointer is over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Hit {
    End(usize, usize),
    Turn(usize),
    Line(usize, DVec2),
}

/// Pixels within which the pointer is on a handle, and the turn handle's distance.
pub(super) const HANDLE_PX: f32 = 9.0;
/// Zoom per point of wheel scroll on the plan: the view scales by `exp(points × this)`
/// (a notch of some 50 points zooms by a tenth).
pub(super) const WHEEL_ZOOM: f32 = 0.002;
pub(super) const TURN_HANDLE_PX: f64 = 28.0;
/// Pixels within which an end or line snaps.
pub(super) const SNAP_PX: f64 = 10.0;

pub(super) fn units_per_px(t: &PlotTransform) -> f64 {
    t.dvalue_dpos()[0].abs()
}

pub(super) fn to_screen(t: &PlotTransform, p: DVec2) -> egui::Pos2 {
    t.position_from_point(&PlotPoint::new(p.x, p.y))
}

/// The handle under `pointer`: ends and the selected wall's turn handle first, then lines.
pub(super) fn hit_test(
    walls: &[(WallRef, WallGeometry)],
    selected: Option<WallRef>,
    t: &PlotTransform,
    pointer: egui::Pos2,
) -> Option<Hit> {
    let reach = TURN_HANDLE_PX * units_per_px(t);
    for (i, (r, w)) in walls.iter().enumerate() {
        if Some(*r) == selected && to_screen(t, turn_handle(w, reach)).distance(pointer) < HANDLE_PX
        {
            return Some(Hit::Turn(i));
        }
    }
    let mut best: Option<(f32, Hit)> = None;
    for (i, (_, w)) in walls.iter().enumerate() {
        for (e, p) in w.ends().into_iter().enumerate() {
            let d = to_screen(t, p).distance(pointer);
            if d < HANDLE_PX && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, Hit::End(i, e)));
            }
        }
    }
    if best.is_some() {
        return best.map(|(_, h)| h);
    }
    for (i, (_, w)) in walls.iter().enumerate() {
        let [a, b] = w.ends();
        let d = distance_to_segment(pointer, to_screen(t, a), to_screen(t, b));
        if d < HANDLE_PX - 2.0 && best.is_none_or(|(b, _)| d < b) {
            let p = t.value_from_position(pointer);
            best = Some((d, Hit::Line(i, DVec2::new(p.x, p.y))));
        }
    }
    best.map(|(_, h)| h)
}

/// The value among `candidates` nearest to `value` within `snap`, else `value`.
pub(super) fn snap_to(
    value: f64,
    candidates: impl IntoIterator<Item = f64>,
    snap: Option<f64>,
) -> f64 {
    let Some(snap) = snap else { return value };
    candidates
        .into_iter()
        .filter(|c| (c - value).abs() <= snap)
        .min_by(|a, b| (a - value).abs().total_cmp(&(b - value).abs()))
        .unwrap_or(value)
}

/// Where the wall lines `a` and `b` meet, when they are not near parallel.
pub(super) fn lines_meet(a: &WallGeometry, b: &WallGeometry) -> Option<DVec2> {
    let (na, nb) = (normal_of(a), normal_of(b));
    let det = na.perp_dot(nb);
    if det.abs() < 0.05 {
        return None;
    }
    Some(DVec2::new(
        (a.position * nb.y - na.y * b.position) / det,
        (na.x * b.position - a.position * nb.x) / det,
    ))
}

/// A point put by hand, snapped (within `snap`) to the nearest wall end, else onto the
/// nearest wall line.
pub fn snap_point(walls: &[(WallRef, WallGeometry)], p: DVec2, snap: Option<f64>) -> DVec2 {
    let Some(snap) = snap else { return p };
    let end = walls
        .iter()
        .flat_map(|(_, w)| w.ends())
        .map(|e| (e.distance(p), e))
        .filter(|(d, _)| *d <= snap)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((_, e)) = end {
        return e;
    }
    walls
        .iter()
        .map(|(_, w)| {
            let n = normal_of(w);
            let along = p.dot(w.direction).clamp(w.extent.0, w.extent.1);
            let on = w.direction * along + n * w.position;
            (on.distance(p), on)
        })
        .filter(|(d, _)| *d <= snap)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(p, |(_, on)| on)
}

/// The wall other than `wall` that has an end where `wall`'s end `end` is (their shared
/// corner), if any.
pub fn corner_partner(
    walls: &[(WallRef, WallGeometry)],
    wall: WallRef,
    end: usize,
) -> Option<WallRef> {
    let (_, w) = walls.iter().find(|(r, _)| *r == wall)?;
    let at = w.ends()[end];
    let tolerance = 1e-6 * (1.0 + at.length());
    walls
        .iter()
        .filter(|(r, g)| *r != wall && g.direction.perp_dot(w.direction).abs() > 0.34)
        .find(|(_, g)| g.ends().iter().any(|e| e.distance(at) < tolerance))
        .map(|(r, _)| *r)
}

/// Which of the two walls meeting at a corner an end drag takes: the one whose line the
/// pointer moved along (`moved`, layout x-z) from `wall`'s end `end`, as `(wall, end)`.
/// An end at no corner is `wall`'s own.
pub fn corner_end_to_drag(
    walls: &[(WallRef, WallGeometry)],
    wall: WallRef,
    end: usize,
    moved: Option<DVec2>,
) -> (WallRef, usize) {
    let geometry = |r: WallRef| walls.iter().find(|(x, _)| *x == r).map(|(_, g)| *g);
    let (Some(partner), Some(moved), Some(own)) =
        (corner_partner(walls, wall, end), moved, geometry(wall))
    else {
        return (wall, end);
    };
    let Some(other) = geometry(partner) else {
        return (wall, end);
    };
    if other.direction.dot(moved).abs() <= own.direction.dot(moved).abs() {
        return (wall, end);
    }
    let at = own.ends()[end];
    let [a, b] = other.ends();
    (partner, usize::from(b.distance(at) < a.distance(at)))
}

/// The edit a drag makes with the pointer at `now` (layout x-z): snapped within `snap`
/// layout units to the other walls' ends and lines (`None`: no snapping), and a turn
/// with `shift` snapped to 15° steps of the layout axes (the room's axes are 0° and 90°).
/// An end at a corner moves the corner (the other wall follows) unless `free`.
/// `None` when the drag would change nothing.
pub fn drag_edit(
    walls: &[(WallRef, WallGeometry)],
    drag: &Drag,
    now: DVec2,
    snap: Option<f64>,
    shift: bool,
    free: bool,
) -> Option<Edit> {
    let (wall, w) = walls.iter().find(|(r, _)| *r == drag.wall())?;
    let others = || walls.iter().filter(move |(r, _)| r != wall).map(|(_, g)| g);
    let n = normal_of(w);
    let edit = match *drag {
        Drag::Line { grab, .. } => {
            let raw = w.position + (now - grab).dot(n);
            let candidates = others().flat_map(|o| {
                let parallel = (o.direction.dot(w.direction).abs() > 0.9998)
                    .then(|| normal_of(o).dot(n) * o.position);
                o.ends().into_iter().map(|e| e.dot(n)).chain(parallel)
            });
            let position = snap_to(raw, candidates, snap);
            Edit::MoveWall {
                wall: *wall,
                offset: position - w.position,
            }
        }
        Drag::End { end, .. } => {
            let raw = now.dot(w.direction);
            let candidates = others().flat_map(|o| {
                let meet = lines_meet(w, o).map(|x| x.dot(w.direction));
                o.ends().into_iter().map(|e| e.dot(w.direction)).chain(meet)
            });
            let with = corner_partner(walls, *wall, end).filter(|_| !free);
            let others_now = || {
                walls
                    .iter()
                    .filter(move |(r, _)| r != wall && Some(*r) != with)
                    .map(|(_, g)| g)
            };
            // A corner moving along the wall snaps to the other walls, not to the wall
            // that follows it.
            let candidates: Vec<f64> = if with.is_some() {
                others_now()
                    .flat_map(|o| {
                        let meet = lines_meet(w, o).map(|x| x.dot(w.direction));
                        o.ends().into_iter().map(|e| e.dot(w.direction)).chain(meet)
                    })
                    .collect()
            } else {
                candidates.collect()
            };
            Edit::MoveWallEnd {
                wall: *wall,
                end,
                along: snap_to(raw, candidates, snap),
                with,
            }
        }
        Drag::Turn { .. } => {
            let towards = now - mid(w);
            if towards.length() < 1e-9 {
                return None;
            }
            // The handle sits on the normal: the wall's direction is a quarter turn back.
            let mut target = towards.y.atan2(towards.x) - std::f64::consts::FRAC_PI_2;
            if shift {
                let step = 15f64.to_radians();
                target = (target / step).round() * step;
            }
            let current = w.direction.y.atan2(w.direction.x);
            let mut delta = target - current;
            // A wall is a line: a half turn is no turn.
            let pi = std::f64::consts::PI;
            delta = (delta + pi).rem_euclid(2.0 * pi) - pi;
            if delta > pi / 2.0 {
                delta -= pi;
            } else if delta < -pi / 2.0 {
                delta += pi;
            }
            Edit::RotateWall {
                wall: *wall,
                angle_rad: delta,
            }
        }
    };
    let nothing = match &edit {
        Edit::MoveWall { offset, .. } => offset.abs() < 1e-9,
        Edit::MoveWallEnd { end, along, .. } => {
            let current = if *end == 0 { w.extent.0 } else { w.extent.1 };
            (along - current).abs() < 1e-9
        }
        Edit::RotateWall { angle_rad, .. } => angle_rad.abs() < 1e-9,
        _ => false,
    };
    (!nothing).then_some(edit)
}

/// The wall end nearest to `pointer` within 12 pixels.
pub(super) fn nearest_end(
    walls: &[(WallRef, WallGeometry)],
    t: &PlotTransform,
    pointer: egui::Pos2,
) -> Option<WallEnd> {
    walls
        .iter()
        .flat_map(|(r, w)| {
            w.ends()
                .into_iter()
                .enumerate()
                .map(move |(e, p)| (WallEnd { wall: *r, end: e }, p))
        })
        .map(|(we, p)| (to_screen(t, p).distance(pointer), we))
        .filter(|(d, _)| *d < 12.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, we)| we)
}

/// The position of a wall end in a layout.
pub fn end_position(walls: &[(WallRef, WallGeometry)], end: WallEnd) -> Option<DVec2> {
    let (_, w) = walls.iter().find(|(r, _)| *r == end.wall)?;
    w.ends().get(end.end).copied()
}
