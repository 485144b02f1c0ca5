//! Rectilinear (Manhattan) room footprints, built as unions of cells of a 3×3 grid.

use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The footprint families the generator draws from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// 4 walls.
    Rectangle,
    /// One corner cut out: 6 walls.
    L,
    /// A notch in the middle of one side: 8 walls.
    U,
    /// Two corners of one side cut out: 8 walls.
    T,
    /// Two opposite corners cut out: 8 walls.
    Z,
    /// All four corners cut out: 12 walls.
    Cross,
    /// A two-step staircase corner: 8 walls.
    Stair,
}

impl Shape {
    /// Every shape, in a fixed order.
    pub const ALL: [Shape; 7] = [
        Shape::Rectangle,
        Shape::L,
        Shape::U,
        Shape::T,
        Shape::Z,
        Shape::Cross,
        Shape::Stair,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Rectangle => "rectangle",
            Shape::L => "l",
            Shape::U => "u",
            Shape::T => "t",
            Shape::Z => "z",
            Shape::Cross => "cross",
            Shape::Stair => "stair",
        }
    }

    /// Number of walls of the footprint (its vertex count).
    pub fn wall_count(self) -> usize {
        match self {
            Shape::Rectangle => 4,
            Shape::L => 6,
            Shape::Cross => 12,
            Shape::U | Shape::T | Shape::Z | Shape::Stair => 8,
        }
    }

    /// Grid cells `(column, row)` removed from the full 3×3 grid.
    fn removed_cells(self) -> &'static [(usize, usize)] {
        match self {
            Shape::Rectangle => &[],
            Shape::L => &[(2, 2)],
            Shape::U => &[(1, 2)],
            Shape::T => &[(0, 0), (2, 0)],
            Shape::Z => &[(0, 2), (2, 0)],
            Shape::Cross => &[(0, 0), (2, 0), (0, 2), (2, 2)],
            Shape::Stair => &[(2, 2), (2, 1), (1, 2)],
        }
    }
}

/// A counter-clockwise rectilinear polygon (metres, footprint frame), no repeated or
/// collinear vertices, with its lower-left bounding-box corner at the origin.
pub fn footprint(shape: Shape, rng: &mut impl Rng) -> Result<Vec<DVec2>> {
    let (columns, rows) = if shape == Shape::Rectangle {
        (
            vec![rng.random_range(3.0..7.0)],
            vec![rng.random_range(2.8..6.0)],
        )
    } else {
        (
            (0..3)
                .map(|_| rng.random_range(1.4..2.8))
                .collect::<Vec<f64>>(),
            (0..3)
                .map(|_| rng.random_range(1.4..2.6))
                .collect::<Vec<f64>>(),
        )
    };
    let edges = |sizes: &[f64]| -> Vec<f64> {
        let mut e = vec![0.0];
        for s in sizes {
            e.push(e[e.len() - 1] + s);
        }
        e
    };
    let (xs, ys) = (edges(&columns), edges(&rows));
    // Boundary of the union of the kept cells, traced exactly on integer grid corners:
    // each cell contributes its four edges counter-clockwise; an edge shared by two kept
    // cells appears once in each direction and cancels.
    let mut edges_ccw: Vec<((usize, usize), (usize, usize))> = Vec::new();
    for column in 0..columns.len() {
        for row in 0..rows.len() {
            if shape.removed_cells().contains(&(column, row)) {
                continue;
            }
            let (c, r) = (column, row);
            for edge in [
                ((c, r), (c + 1, r)),
                ((c + 1, r), (c + 1, r + 1)),
                ((c + 1, r + 1), (c, r + 1)),
                ((c, r + 1), (c, r)),
            ] {
                if let Some(i) = edges_ccw.iter().position(|e| *e == (edge.1, edge.0)) {
                    edges_ccw.swap_remove(i);
                } else {
                    edges_ccw.push(edge);
                }
            }
        }
    }
    let Some(&(first, _)) = edges_ccw.iter().min() else {
        return Err(Error::Degenerate(format!(
            "footprint {}: no cells",
            shape.name()
        )));
    };
    let mut ring = Vec::with_capacity(edges_ccw.len());
    let mut corner = first;
    for _ in 0..edges_ccw.len() {
        ring.push(DVec2::new(xs[corner.0], ys[corner.1]));
        let Some(&(_, next)) = edges_ccw.iter().find(|e| e.0 == corner) else {
            return Err(Error::Degenerate(format!(
                "footprint {}: open boundary",
                shape.name()
            )));
        };
        corner = next;
        if corner == first {
            break;
        }
    }
    if corner != first {
        return Err(Error::Degenerate(format!(
            "footprint {}: cells do not form one simple polygon",
            shape.name()
        )));
    }
    Ok(simplify_ring(ring))
}

/// Drops the closing duplicate, repeated and collinear vertices; orients CCW.
pub fn simplify_ring(mut ring: Vec<DVec2>) -> Vec<DVec2> {
    if ring.len() > 1 && ring[0].distance(ring[ring.len() - 1]) < 1e-9 {
        ring.pop();
    }
    ring.dedup_by(|a, b| a.distance(*b) < 1e-9);
    let mut changed = true;
    while changed && ring.len() > 3 {
        changed = false;
        for i in 0..ring.len() {
            let prev = ring[(i + ring.len() - 1) % ring.len()];
            let next = ring[(i + 1) % ring.len()];
            if (ring[i] - prev).perp_dot(next - ring[i]).abs() < 1e-9 {
                ring.remove(i);
                changed = true;
                break;
            }
        }
    }
    if signed_area(&ring) < 0.0 {
        ring.reverse();
    }
    ring
}

/// Signed area (positive for counter-clockwise).
pub fn signed_area(ring: &[DVec2]) -> f64 {
    (0..ring.len())
        .map(|i| ring[i].perp_dot(ring[(i + 1) % ring.len()]))
        .sum::<f64>()
        / 2.0
}

/// Whether `point` is strictly inside the polygon (even-odd rule).
pub fn contains(ring: &[DVec2], point: DVec2) -> bool {
    let mut inside = false;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        if (a.y > point.y) != (b.y > point.y) {
            let x = a.x + (point.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if point.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `point` to the polygon's boundary.
pub fn distance_to_boundary(ring: &[DVec2], point: DVec2) -> f64 {
    (0..ring.len())
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
            let t = ((point - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            point.distance(a + (b - a) * t)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn wall_counts_per_shape() {
        for seed in 0..40 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for (shape, walls) in [
                (Shape::Rectangle, 4),
                (Shape::L, 6),
                (Shape::U, 8),
                (Shape::T, 8),
                (Shape::Z, 8),
                (Shape::Cross, 12),
                (Shape::Stair, 8),
            ] {
                let ring = footprint(shape, &mut rng).unwrap();
                assert_eq!(ring.len(), walls, "{shape:?}: {ring:?}");
                assert_eq!(shape.wall_count(), walls);
                assert!(signed_area(&ring) > 0.0);
                // Rectilinear: every edge is axis-aligned.
                for i in 0..ring.len() {
                    let d = ring[(i + 1) % ring.len()] - ring[i];
                    assert!(
                        d.x.abs() < 1e-9 || d.y.abs() < 1e-9,
                        "{shape:?} edge {i}: {d:?}"
                    );
                    assert!(d.length() > 1.0, "{shape:?} edge {i} is short: {d:?}");
                }
            }
        }
    }

    #[test]
    fn containment_and_distance() {
        let square = vec![
            DVec2::ZERO,
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        assert!(contains(&square, DVec2::new(1.0, 1.0)));
        assert!(!contains(&square, DVec2::new(3.0, 1.0)));
        assert!((distance_to_boundary(&square, DVec2::new(1.0, 0.5)) - 0.5).abs() < 1e-12);
    }
}
