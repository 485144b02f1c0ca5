//! What an edit did to a layout, said in words: the walls it removed or added, a drawn
//! wall that joins no other, the outline opening or closing, the area changing. The
//! window appends it to the edit's status so that nothing changes silently.

use super::layout::{Layout, LayoutPlane};
use super::wall_ref::WallRef;

/// Relative change of the floor area below which it is not mentioned.
const AREA_UNCHANGED: f64 = 1e-3;

/// The wall a layout plane is, as edits name it: a drawn wall by its id, a detected one by
/// its first member region; `None` for the floor, the ceiling or a wall with no members.
pub fn wall_ref_of(plane: &LayoutPlane) -> Option<WallRef> {
    let wall = plane.wall?;
    Some(match wall.drawn {
        Some(id) => WallRef::Drawn(id),
        None => WallRef::Region(*plane.members.first()?),
    })
}

/// Whether two wall planes are the same wall before and after an edit: the same drawn
/// id, or detected walls sharing a member region (a wall that lost one of its regions
/// stays the same wall).
fn same_wall(a: &LayoutPlane, b: &LayoutPlane) -> bool {
    match (a.wall.and_then(|w| w.drawn), b.wall.and_then(|w| w.drawn)) {
        (Some(x), Some(y)) => x == y,
        (None, None) => a.members.iter().any(|m| b.members.contains(m)),
        _ => false,
    }
}

fn walls(layout: &Layout) -> impl Iterator<Item = &LayoutPlane> {
    layout.planes.iter().filter(|p| p.wall.is_some())
}

/// What an edit did to a layout ([`describe_change`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayoutChange {
    /// One phrase per consequence, in order; empty when nothing a person would miss
    /// changed.
    pub said: Vec<String>,
    /// Whether any of them loses something (a wall removed, the outline opened, a drawn
    /// wall joining nothing, the area gone): the window shows it as a warning.
    pub warns: bool,
}

/// The consequences of going from `before` to `after`, one phrase each, empty when the
/// walls, the outline's gaps and the area are as they were: `removes the wall of view 0
/// region 3`, `drawn wall 1 meets no other wall: the outline closes across to it`,
/// `the outline now has 1 gap (2.10 m), was 0`, `area 49.18 m² now 38.02 m²`. Figures in
/// metres when `after` is metric, else run units.
pub fn describe_change(before: &Layout, after: &Layout) -> LayoutChange {
    let mut said = Vec::new();
    let mut warns = false;
    let name = |p: &LayoutPlane| wall_ref_of(p).map_or("a wall".to_string(), |w| w.describe());
    let removed: Vec<String> = walls(before)
        .filter(|b| !walls(after).any(|a| same_wall(a, b)))
        .map(name)
        .collect();
    if !removed.is_empty() {
        said.push(format!("removes {}", removed.join(", ")));
        warns = true;
    }
    let added: Vec<&LayoutPlane> = walls(after)
        .filter(|a| !walls(before).any(|b| same_wall(a, b)))
        .collect();
    if !added.is_empty() {
        said.push(format!(
            "adds {}",
            added.iter().map(|p| name(p)).collect::<Vec<_>>().join(", ")
        ));
    }
    // Openings that went with their wall (an opening edit itself says what it does).
    let lost: Vec<String> = before
        .openings
        .iter()
        .filter(|b| !after.openings.iter().any(|a| a.opening.id == b.opening.id))
        .filter(|b| after.find_wall(b.opening.wall).is_none())
        .map(|b| b.opening.describe())
        .collect();
    if !lost.is_empty() {
        said.push(format!("removes {} with its wall", lost.join(", ")));
        warns = true;
    }
    // A wall added that shares a corner with no other: the outline reaches it by gaps.
    let outline = after.outline();
    let order: Vec<usize> = after
        .wall_order
        .iter()
        .copied()
        .filter(|&i| after.planes.get(i).is_some_and(|p| p.wall.is_some()))
        .collect();
    for plane in &added {
        let Some(at) = order.iter().position(|&i| i == plane.id) else {
            said.push(format!("{} is not part of the outline", name(plane)));
            warns = true;
            continue;
        };
        let n = outline.edges.len();
        let joined = (0..n).any(|e| {
            outline.edges[e] == Some(at)
                && (outline.edges[(e + n - 1) % n].is_some()
                    || outline.edges[(e + 1) % n].is_some())
        });
        if !joined && order.len() > 1 {
            warns = true;
            said.push(format!(
                "{} meets no other wall: the outline closes across to it",
                name(plane)
            ));
        }
    }
    let (m0, m1) = (before.measurements(), after.measurements());
    let unit = if m1.metric { "m" } else { "u" };
    if m1.open_gaps != m0.open_gaps {
        warns |= m1.open_gaps > m0.open_gaps;
        said.push(match m1.open_gaps {
            0 => "the outline closes".to_string(),
            gaps => format!(
                "the outline now has {gaps} gap{} ({:.2} {unit}), was {}",
                if gaps == 1 { "" } else { "s" },
                m1.open_length,
                m0.open_gaps
            ),
        });
    }
    match (m0.floor_area, m1.floor_area) {
        (Some(a0), Some(a1)) if (a1 - a0).abs() > AREA_UNCHANGED * a0.abs().max(a1.abs()) => {
            said.push(format!("area {a0:.2} {unit}² now {a1:.2} {unit}²"));
        }
        (Some(_), None) => {
            warns = true;
            said.push(if m1.crosses_itself {
                "no area: the outline crosses itself".to_string()
            } else {
                "no area: fewer than three corners".to_string()
            });
        }
        (None, Some(a1)) => said.push(format!("area {a1:.2} {unit}²")),
        _ => {}
    }
    LayoutChange { said, warns }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;
    use crate::model::test_rooms::walls_layout;
    use glam::DVec2;

    fn v(x: f64, z: f64) -> DVec2 {
        DVec2::new(x, z)
    }

    /// A 4 × 3 room, closed.
    fn square() -> Vec<[DVec2; 2]> {
        vec![
            [v(0.0, 0.0), v(4.0, 0.0)],
            [v(4.0, 0.0), v(4.0, 3.0)],
            [v(4.0, 3.0), v(0.0, 3.0)],
            [v(0.0, 3.0), v(0.0, 0.0)],
        ]
    }

    #[test]
    fn an_unchanged_layout_says_nothing() {
        let room = walls_layout(&square(), Some(1.0));
        assert_eq!(
            describe_change(&room, &room.clone()),
            LayoutChange::default()
        );
    }

    #[test]
    fn a_removed_wall_opens_the_outline_and_is_named() {
        let before = walls_layout(&square(), None);
        let mut after = before.clone();
        after.planes.retain(|p| p.id != 1);
        after.wall_order.retain(|&i| i != 1);
        for (k, p) in after.planes.iter_mut().enumerate() {
            p.id = k;
        }
        after.wall_order = (0..after.planes.len()).collect();
        let change = describe_change(&before, &after);
        let said = &change.said;
        assert_eq!(said[0], "removes the wall of view 0 region 1", "{said:?}");
        assert!(change.warns);
        // The outline closes straight across where the wall was: same area, one gap.
        assert_eq!(
            said[1..],
            ["the outline now has 1 gap (3.00 u), was 0".to_string()],
            "{said:?}"
        );
    }

    #[test]
    fn a_drawn_wall_far_outside_the_room_is_said_to_join_nothing() {
        let mut walls = square();
        walls.insert(2, [v(10.0, 0.0), v(10.0, 3.0)]);
        let before = walls_layout(&square(), Some(1.0));
        let mut after = walls_layout(&walls, Some(1.0));
        for p in &mut after.planes {
            if p.id == 2 {
                p.wall.as_mut().unwrap().drawn = Some(0);
            } else if p.id > 2 {
                // Keep the detected walls' names as they were.
                p.members = vec![crate::model::RegionRef {
                    view: 0,
                    region: p.id - 1,
                }];
            }
        }
        let change = describe_change(&before, &after);
        let said = &change.said;
        assert!(said.iter().any(|s| s == "adds drawn wall 0"), "{said:?}");
        assert!(
            said.iter()
                .any(|s| s == "drawn wall 0 meets no other wall: the outline closes across to it"),
            "{said:?}"
        );
        // Reached across and back, the outline encloses another area, and says so.
        assert!(
            said.iter().any(|s| s.starts_with("area 12.00 m² now ")),
            "{said:?}"
        );
        assert!(
            said.iter()
                .any(|s| s == "the outline now has 2 gaps (12.71 m), was 0"),
            "{said:?}"
        );
        assert!(!said.iter().any(|s| s.starts_with("removes")), "{said:?}");
        assert!(change.warns);
    }

    #[test]
    fn a_drawn_wall_at_a_corner_joins() {
        // A wall drawn to close an open side.
        let open: Vec<[DVec2; 2]> = square().into_iter().take(3).collect();
        let before = walls_layout(&open, None);
        let mut after = walls_layout(&square(), None);
        after.planes[3].wall.as_mut().unwrap().drawn = Some(4);
        let change = describe_change(&before, &after);
        let said = &change.said;
        assert!(said.iter().any(|s| s == "adds drawn wall 4"), "{said:?}");
        assert!(said.iter().any(|s| s == "the outline closes"), "{said:?}");
        assert!(
            !said.iter().any(|s| s.contains("meets no other")),
            "{said:?}"
        );
        assert!(!change.warns, "closing the outline loses nothing");
    }
}
