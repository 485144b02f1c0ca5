//! A layout's outline seen from above (its walls as one closed polygon) and the
//! measurements taken from it: floor area, perimeter, gaps, ceiling height.

use glam::DVec2;

use super::Layout;

impl Layout {
    /// The room's outline seen from above ([`outline_of_walls`] over the walls in
    /// `wall_order`): the floor and ceiling polygons are made from the same outline.
    pub fn outline(&self) -> Outline {
        let ends: Vec<[DVec2; 2]> = self
            .wall_order
            .iter()
            .filter_map(|&i| self.planes.get(i)?.wall)
            .map(|w| w.ends())
            .collect();
        outline_of_walls(&ends)
    }

    /// Floor area, perimeter (walls and the gaps between walls that do not meet) and
    /// ceiling height, all from one closed [`Outline`], in metres when the layout is
    /// metric (`metres_per_unit`), else in run units.
    pub fn measurements(&self) -> Measurements {
        let unit = self.metres_per_unit.unwrap_or(1.0);
        let outline = self.outline();
        let n = outline.corners.len();
        let (mut twice_area, mut walled, mut open, mut gaps) = (0.0, 0.0, 0.0, 0);
        for i in 0..n {
            let (a, b) = (outline.corners[i], outline.corners[(i + 1) % n]);
            twice_area += a.perp_dot(b);
            match outline.edges.get(i).copied().flatten() {
                Some(_) => walled += a.distance(b),
                None => {
                    open += a.distance(b);
                    gaps += 1;
                }
            }
        }
        let polygon = n >= 3;
        let crosses_itself = polygon && outline.crosses_itself();
        Measurements {
            metric: self.metres_per_unit.is_some(),
            floor_area: (polygon && !crosses_itself)
                .then_some(twice_area.abs() / 2.0 * unit * unit),
            perimeter: polygon.then_some((walled + open) * unit),
            walls_length: walled * unit,
            open_length: open * unit,
            open_gaps: gaps,
            crosses_itself,
            ceiling_height: match (self.floor_y, self.ceiling_y) {
                (Some(f), Some(c)) => Some((c - f) * unit),
                _ => None,
            },
        }
    }
}

/// What the side bar shows of a layout ([`Layout::measurements`]), all from its
/// [`Outline`]: `perimeter = walls_length + open_length`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements {
    /// Whether the figures are metres (else run units).
    pub metric: bool,
    /// Floor area (m² or units²) inside the outline, when it has three corners or more
    /// and does not cross itself.
    pub floor_area: Option<f64>,
    /// Length of the closed outline: its walls and its gaps.
    pub perimeter: Option<f64>,
    /// The walls' lengths summed (every wall is one edge of the outline).
    pub walls_length: f64,
    /// The gaps' lengths summed: where consecutive walls do not meet, the outline closes
    /// across straight.
    pub open_length: f64,
    /// How many gaps the outline closes across.
    pub open_gaps: usize,
    /// The outline crosses itself (no area is given).
    pub crosses_itself: bool,
    /// Ceiling over floor.
    pub ceiling_height: Option<f64>,
}

/// A room's walls seen from above as one closed polygon (layout x-z, run units):
/// `edges[i]` runs from `corners[i]` to `corners[(i + 1) % n]` along the wall of that
/// index (into the walls it was made from), or across a gap (`None`) where consecutive
/// walls do not meet.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outline {
    /// The corners in order.
    pub corners: Vec<DVec2>,
    /// For each edge, the wall along it.
    pub edges: Vec<Option<usize>>,
}

impl Outline {
    /// Whether two edges that are not neighbours cross or touch.
    pub fn crosses_itself(&self) -> bool {
        let n = self.corners.len();
        let edge = |i: usize| (self.corners[i], self.corners[(i + 1) % n]);
        let side = |a: DVec2, b: DVec2, p: DVec2| (b - a).perp_dot(p - a);
        let cross = |(a, b): (DVec2, DVec2), (c, d): (DVec2, DVec2)| {
            let (d1, d2) = (side(a, b, c), side(a, b, d));
            let (d3, d4) = (side(c, d, a), side(c, d, b));
            d1 * d2 < 0.0 && d3 * d4 < 0.0
        };
        (0..n).any(|i| {
            (i + 2..n)
                .filter(|&j| !(i == 0 && j == n - 1))
                .any(|j| cross(edge(i), edge(j)))
        })
    }
}

/// Two points closer than this (run units) are one corner of an outline.
const SAME_CORNER: f64 = 1e-9;

/// The closed outline through walls given in order around the room, each as its two
/// ends: the first wall is left by the end nearer the second wall, every later wall is
/// entered by the end nearer where the outline stands, and a gap closes every place
/// where consecutive walls do not share a corner (also last to first).
pub fn outline_of_walls(walls: &[[DVec2; 2]]) -> Outline {
    let mut outline = Outline::default();
    let push = |outline: &mut Outline, p: DVec2, along: Option<usize>| {
        if outline
            .corners
            .last()
            .is_none_or(|l| l.distance(p) > SAME_CORNER)
        {
            if !outline.corners.is_empty() {
                outline.edges.push(along);
            }
            outline.corners.push(p);
        }
    };
    for (i, ends) in walls.iter().enumerate() {
        let entry = match (outline.corners.last(), walls.get(i + 1)) {
            (Some(&at), _) => usize::from(ends[1].distance(at) < ends[0].distance(at)),
            (None, Some(next)) => {
                let gap = |e: usize| next[0].distance(ends[e]).min(next[1].distance(ends[e]));
                usize::from(gap(0) < gap(1))
            }
            (None, None) => 0,
        };
        push(&mut outline, ends[entry], None);
        push(&mut outline, ends[1 - entry], Some(i));
    }
    let n = outline.corners.len();
    if n > 1 && outline.corners[0].distance(outline.corners[n - 1]) <= SAME_CORNER {
        // The last corner is the first: the edge into it closes the outline.
        outline.corners.pop();
    } else if n > 1 {
        outline.edges.push(None);
    }
    outline
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_rooms::{l_walls, walls_layout};

    #[test]
    fn an_l_room_measures_its_known_area_and_perimeter_in_units_and_metres() {
        let m = walls_layout(&l_walls(), None).measurements();
        assert!((m.floor_area.unwrap() - 12.0).abs() < 1e-9, "{m:?}");
        assert!((m.perimeter.unwrap() - 16.0).abs() < 1e-9, "{m:?}");
        assert!(
            (m.walls_length - 16.0).abs() < 1e-9 && m.open_length == 0.0,
            "{m:?}"
        );
        assert_eq!((m.open_gaps, m.crosses_itself, m.metric), (0, false, false));
        assert!((m.ceiling_height.unwrap() - 2.5).abs() < 1e-12);
        let m = walls_layout(&l_walls(), Some(0.5)).measurements();
        assert!((m.floor_area.unwrap() - 3.0).abs() < 1e-9, "{m:?}");
        assert!((m.perimeter.unwrap() - 8.0).abs() < 1e-9, "{m:?}");
        assert!(m.metric);
    }

    #[test]
    fn a_missing_wall_is_a_gap_the_perimeter_counts_once_and_says_so() {
        // The L without its wall from (2, 4) to (0, 4), and its last wall given from its
        // far end: the outline must not run out along it and back (a spike).
        let mut walls = l_walls();
        walls.remove(4);
        let last = walls.len() - 1;
        walls[last].reverse();
        let layout = walls_layout(&walls, None);
        let outline = layout.outline();
        assert_eq!(outline.corners.len(), 6, "{outline:?}");
        assert_eq!(outline.edges.iter().filter(|e| e.is_none()).count(), 1);
        let m = layout.measurements();
        assert!((m.perimeter.unwrap() - 16.0).abs() < 1e-9, "{m:?}");
        assert!((m.walls_length - 14.0).abs() < 1e-9, "{m:?}");
        assert!(
            (m.open_length - 2.0).abs() < 1e-9 && m.open_gaps == 1,
            "{m:?}"
        );
        assert!((m.floor_area.unwrap() - 12.0).abs() < 1e-9, "{m:?}");
        let sum: f64 = walls.iter().map(|[a, b]| a.distance(*b)).sum();
        assert!((m.walls_length - sum).abs() < 1e-9);
    }

    #[test]
    fn an_outline_that_crosses_itself_has_no_area() {
        // A second wall drawn straight across the first: no floor area can be read.
        let walls = [
            [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)],
            [DVec2::new(2.0, -1.0), DVec2::new(2.0, 5.0)],
        ];
        let m = walls_layout(&walls, None).measurements();
        assert!(m.crosses_itself, "{m:?}");
        assert_eq!(m.floor_area, None);
        assert!((m.walls_length - 10.0).abs() < 1e-9, "{m:?}");
        assert!(m.perimeter.unwrap() > m.walls_length);
        // Two facing walls close into a rectangle that does not cross itself.
        let facing = [
            [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)],
            [DVec2::new(0.0, 4.0), DVec2::new(4.0, 4.0)],
        ];
        let m = walls_layout(&facing, None).measurements();
        assert!((m.floor_area.unwrap() - 16.0).abs() < 1e-9, "{m:?}");
        assert_eq!(m.open_gaps, 2);
    }
}
