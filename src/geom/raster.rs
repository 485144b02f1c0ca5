use glam::DVec2;

/// Visits every pixel `(column, row)` of a `width × height` image whose centre
/// `(column + 0.5, row + 0.5)` lies inside `polygon` (even-odd rule, continuous pixel
/// coordinates). Edges are half-open, so two polygons sharing an edge never both claim a
/// pixel and never both miss it.
pub fn fill_polygon(width: u32, height: u32, polygon: &[DVec2], mut visit: impl FnMut(u32, u32)) {
    if polygon.len() < 3 || width == 0 || height == 0 {
        return;
    }
    if polygon.iter().any(|p| !p.is_finite()) {
        return;
    }
    let (min_y, max_y) = polygon
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let first_row = ((min_y - 0.5).ceil().max(0.0)) as u32;
    let last_row = ((max_y - 0.5).floor().min(height as f64 - 1.0)).max(-1.0);
    if last_row < 0.0 {
        return;
    }
    let last_row = last_row as u32;
    let mut crossings: Vec<f64> = Vec::with_capacity(8);
    for row in first_row..=last_row {
        let yc = row as f64 + 0.5;
        crossings.clear();
        for (i, p) in polygon.iter().enumerate() {
            let q = polygon[(i + 1) % polygon.len()];
            if (p.y <= yc) != (q.y <= yc) {
                crossings.push(p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y));
            }
        }
        crossings.sort_by(f64::total_cmp);
        for span in crossings.chunks_exact(2) {
            let start = (span[0] - 0.5).ceil().max(0.0);
            let end = (span[1] - 0.5).ceil().min(width as f64);
            if end <= start {
                continue;
            }
            for column in start as u32..end as u32 {
                visit(column, row);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(polygon: &[DVec2], width: u32, height: u32) -> usize {
        let mut n = 0;
        fill_polygon(width, height, polygon, |_, _| n += 1);
        n
    }

    #[test]
    fn rectangle_on_pixel_edges_covers_exactly_its_pixels() {
        let rect = [
            DVec2::new(2.0, 1.0),
            DVec2::new(6.0, 1.0),
            DVec2::new(6.0, 4.0),
            DVec2::new(2.0, 4.0),
        ];
        let mut pixels = Vec::new();
        fill_polygon(10, 10, &rect, |c, r| pixels.push((c, r)));
        assert_eq!(pixels.len(), 12);
        assert_eq!(pixels[0], (2, 1));
        assert_eq!(*pixels.last().unwrap(), (5, 3));
    }

    #[test]
    fn shared_edge_splits_pixels_exactly_once() {
        let left = [
            DVec2::new(0.0, 0.0),
            DVec2::new(3.3, 0.0),
            DVec2::new(5.7, 8.0),
            DVec2::new(0.0, 8.0),
        ];
        let right = [
            DVec2::new(3.3, 0.0),
            DVec2::new(8.0, 0.0),
            DVec2::new(8.0, 8.0),
            DVec2::new(5.7, 8.0),
        ];
        assert_eq!(count(&left, 8, 8) + count(&right, 8, 8), 64);
    }

    #[test]
    fn clips_to_the_image_and_ignores_degenerate_input() {
        let big = [
            DVec2::new(-100.0, -100.0),
            DVec2::new(100.0, -100.0),
            DVec2::new(100.0, 100.0),
            DVec2::new(-100.0, 100.0),
        ];
        assert_eq!(count(&big, 4, 3), 12);
        assert_eq!(count(&big[..2], 4, 3), 0);
        assert_eq!(count(&[DVec2::NAN, DVec2::ONE, DVec2::ZERO], 4, 3), 0);
    }
}
