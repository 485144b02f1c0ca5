//! Where to put a text label beside a line so that it covers no line and no other label:
//! the floor plan's lengths in the window and in `floorplan.svg`. All in one 2D drawing
//! frame (screen points or SVG user units, y either way), sizes in its unit.

use glam::DVec2;

/// An axis-aligned box in the drawing frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelBox {
    /// The corner with the smaller coordinates.
    pub min: DVec2,
    /// The corner with the larger coordinates.
    pub max: DVec2,
}

impl LabelBox {
    /// The box of `size` centred on `centre`.
    pub fn centred(centre: DVec2, size: DVec2) -> Self {
        Self {
            min: centre - size / 2.0,
            max: centre + size / 2.0,
        }
    }

    /// Its centre.
    pub fn centre(&self) -> DVec2 {
        (self.min + self.max) / 2.0
    }

    /// Whether the two boxes share any area (touching edges do not count).
    pub fn overlaps(&self, other: &LabelBox) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// Grown by `by` on every side.
    pub fn grown(&self, by: f64) -> Self {
        Self {
            min: self.min - DVec2::splat(by),
            max: self.max + DVec2::splat(by),
        }
    }
}

/// Whether the segment `a`–`b` passes through the box's interior (Liang–Barsky clipping).
pub fn segment_hits_box(a: DVec2, b: DVec2, area: &LabelBox) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - area.min.x),
        (d.x, area.max.x - a.x),
        (-d.y, a.y - area.min.y),
        (d.y, area.max.y - a.y),
    ] {
        if p == 0.0 {
            if q <= 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 < t1
}

/// A drawing's lines and the labels placed on it so far.
#[derive(Clone, Debug, Default)]
pub struct LabelPlacer {
    /// Each line's two ends and half its stroke width.
    lines: Vec<(DVec2, DVec2, f64)>,
    placed: Vec<LabelBox>,
}

impl LabelPlacer {
    /// A placer for a drawing of these lines (ends and half the stroke width).
    pub fn new(lines: impl IntoIterator<Item = (DVec2, DVec2, f64)>) -> Self {
        Self {
            lines: lines.into_iter().collect(),
            placed: Vec::new(),
        }
    }

    /// The labels placed so far.
    pub fn placed(&self) -> &[LabelBox] {
        &self.placed
    }

    /// Whether a label box at `area` keeps `margin` clear of every line and every placed
    /// label.
    pub fn is_clear(&self, area: &LabelBox, margin: f64) -> bool {
        let grown = area.grown(margin);
        !self.placed.iter().any(|p| p.overlaps(&grown))
            && !self
                .lines
                .iter()
                .any(|(a, b, half)| segment_hits_box(*a, *b, &grown.grown(*half)))
    }

    /// Places a label of `size` beside the line through `at` (a point on it) whose
    /// normal is `normal`: on the normal's side first, then the other, then slid along
    /// the line, then further out, the first place that keeps `margin` clear of every
    /// line and label; where none is, the first place tried. Returns its centre and
    /// records it.
    pub fn place(&mut self, at: DVec2, normal: DVec2, size: DVec2, margin: f64) -> DVec2 {
        let n = normal.try_normalize().unwrap_or(DVec2::Y);
        let along = n.perp();
        // How far the box reaches along the normal and along the line from its centre.
        let reach = n.x.abs() * size.x / 2.0 + n.y.abs() * size.y / 2.0;
        let reach_along = along.x.abs() * size.x / 2.0 + along.y.abs() * size.y / 2.0;
        let own_half = self
            .lines
            .iter()
            .filter(|(a, b, _)| {
                let (ab, ap) = (*b - *a, at - *a);
                ab.perp_dot(ap).abs() <= 1e-9 * ab.length().max(1.0)
            })
            .map(|(_, _, half)| *half)
            .fold(0.0, f64::max);
        let mut first = None;
        for out in 0..4 {
            let distance = own_half + 2.0 * margin + reach + out as f64 * (2.0 * reach + margin);
            for slide in [0.0, 1.0, -1.0] {
                for side in [1.0, -1.0] {
                    let centre =
                        at + n * side * distance + along * slide * (2.0 * reach_along + margin);
                    let area = LabelBox::centred(centre, size);
                    first.get_or_insert(area);
                    if self.is_clear(&area, margin) {
                        self.placed.push(area);
                        return centre;
                    }
                }
            }
        }
        let area = first.unwrap_or(LabelBox::centred(at, size));
        self.placed.push(area);
        area.centre()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn a_segment_through_or_beside_a_box() {
        let area = LabelBox::centred(v(0.0, 0.0), v(4.0, 2.0));
        assert!(segment_hits_box(v(-5.0, 0.0), v(5.0, 0.0), &area));
        assert!(segment_hits_box(v(0.0, -5.0), v(0.0, 5.0), &area));
        assert!(
            segment_hits_box(v(0.5, 0.5), v(9.0, 9.0), &area),
            "one end inside"
        );
        assert!(
            !segment_hits_box(v(-5.0, 1.5), v(5.0, 1.5), &area),
            "passes above"
        );
        assert!(
            !segment_hits_box(v(3.0, -5.0), v(3.0, 5.0), &area),
            "passes beside"
        );
        assert!(!segment_hits_box(v(-5.0, 5.0), v(5.0, 4.0), &area));
    }

    /// A wide label beside a vertical line clears it by its half width, not by a fixed
    /// offset (the plan's length labels used to sit across vertical walls).
    #[test]
    fn a_wide_label_beside_a_vertical_line_clears_it() {
        let mut placer = LabelPlacer::new([(v(0.0, -50.0), v(0.0, 50.0), 4.5)]);
        let size = v(60.0, 14.0);
        let centre = placer.place(v(0.0, 0.0), v(1.0, 0.0), size, 2.0);
        assert!(centre.y.abs() < 1e-9);
        assert!(centre.x - 30.0 >= 4.5 + 2.0, "{centre}");
        assert!(centre.x - 30.0 < 12.0, "beside, not far: {centre}");
        // Beside a horizontal line the same label sits just above or below it.
        let mut placer = LabelPlacer::new([(v(-50.0, 0.0), v(50.0, 0.0), 4.5)]);
        let centre = placer.place(v(0.0, 0.0), v(0.0, 1.0), size, 2.0);
        assert!(centre.y - 7.0 >= 6.5 && centre.y - 7.0 < 12.0, "{centre}");
    }

    /// Two labels at the same place on one line (a wall's length and a measurement of
    /// it): the second goes to the other side, never on top ("7.47.42 u").
    #[test]
    fn a_second_label_at_the_same_place_does_not_overlap_the_first() {
        let mut placer = LabelPlacer::new([(v(-50.0, 0.0), v(50.0, 0.0), 4.5)]);
        let size = v(40.0, 14.0);
        let a = placer.place(v(0.0, 0.0), v(0.0, 1.0), size, 2.0);
        let b = placer.place(v(0.0, 0.0), v(0.0, 1.0), size, 2.0);
        assert!(a.y > 0.0 && b.y < 0.0, "{a} {b}");
        let c = placer.place(v(0.0, 0.0), v(0.0, 1.0), size, 2.0);
        let boxes = placer.placed();
        for i in 0..3 {
            for j in 0..i {
                assert!(!boxes[i].overlaps(&boxes[j]), "{a} {b} {c}");
            }
        }
    }

    /// In a corner the label avoids the other wall too.
    #[test]
    fn a_label_near_a_corner_avoids_the_other_wall() {
        let lines = [
            (v(0.0, 0.0), v(30.0, 0.0), 4.5),
            (v(30.0, 0.0), v(30.0, 60.0), 4.5),
        ];
        let mut placer = LabelPlacer::new(lines);
        let centre = placer.place(v(15.0, 0.0), v(0.0, 1.0), v(40.0, 14.0), 2.0);
        let area = LabelBox::centred(centre, v(40.0, 14.0));
        for (a, b, half) in lines {
            assert!(!segment_hits_box(a, b, &area.grown(half)), "{centre}");
        }
    }
}
