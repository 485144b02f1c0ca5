use super::*;

/// The pixels of `pixels` (sorted indices into a `width × height` image) whose square
/// window of half-width `radius` lies inside the image and inside the region.
fn interior_pixels(pixels: &[u32], width: usize, height: usize, radius: usize) -> usize {
    interior_mask(pixels, width, height, radius)
        .iter()
        .filter(|&&b| b)
        .count()
}

/// A camera looking at a wall 3 m ahead (top half) over a floor 1.5 m below (bottom).
fn wall_and_floor(width: u32, height: u32) -> Pointmap {
    let f = width as f64 / 2.0;
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let mut points = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let ray = DVec3::new((x as f64 + 0.5 - cx) / f, (y as f64 + 0.5 - cy) / f, 1.0);
            // Wall z = 3; floor y = 1.5 (OpenCV y down): the nearer hit.
            let t_wall = 3.0f64;
            let t_floor = if ray.y > 0.0 {
                1.5 / ray.y
            } else {
                f64::INFINITY
            };
            let p = ray * t_wall.min(t_floor);
            points.push([p.x as f32, p.y as f32, p.z as f32]);
        }
    }
    let n = points.len();
    Pointmap::new(width, height, points, vec![10.0; n]).unwrap()
}

#[test]
fn a_strip_along_a_crease_has_no_interior_and_a_block_has() {
    let (w, h) = (40, 30);
    // A strip 4 pixels wide and 20 high: no 5×5 window inside it.
    let strip: Vec<u32> = (5..25)
        .flat_map(|y| (10..14).map(move |x| (y * w + x) as u32))
        .collect();
    assert_eq!(interior_pixels(&strip, w, h, 2), 0);
    // A 10×8 block: its interior is 6×4.
    let block: Vec<u32> = (5..13)
        .flat_map(|y| (10..20).map(move |x| (y * w + x) as u32))
        .collect();
    assert_eq!(interior_pixels(&block, w, h, 2), 24);
    // Touching the image's edge: the window must lie inside the image too.
    let edge: Vec<u32> = (0..8)
        .flat_map(|y| (0..10).map(move |x| (y * w + x) as u32))
        .collect();
    assert_eq!(interior_pixels(&edge, w, h, 2), 6 * 4);
}

#[test]
fn finds_the_wall_and_the_floor() {
    let map = wall_and_floor(128, 96);
    let mut regions = planes_from_pointmap(&map).unwrap().regions;
    regions.sort_by_key(|r| std::cmp::Reverse(r.pixels.len()));
    // The two largest are the wall and the floor; anything else is a thin strip along
    // their crease.
    let kinds = [regions[0].kind, regions[1].kind];
    assert!(
        kinds.contains(&PlaneKind::Wall) && kinds.contains(&PlaneKind::Floor),
        "{kinds:?}"
    );
    let main = regions[0].pixels.len() + regions[1].pixels.len();
    assert!(main as f64 > 0.85 * (128.0 * 96.0), "{main}");
    for strip in &regions[2..] {
        assert!(strip.pixels.len() < 300, "{}", strip.pixels.len());
    }
}

/// A corner as a depth image gives it: a wall 3 m ahead and a side wall 0.4 m to the
/// right seen at a grazing angle, z-depth rendered at 320×180, rounded to millimetres
/// (a 16-bit depth PNG) and resized nearest-neighbour to 512×288, the points its rays
/// times that depth; with the side wall's pixels.
fn quantised_corner() -> (Pointmap, Vec<usize>) {
    let (w, h, sw, sh) = (512usize, 288usize, 320usize, 180usize);
    let ray = |x: f64, y: f64, width: usize, height: usize| {
        let f = width as f64 / 2.0;
        DVec3::new(
            (x + 0.5 - width as f64 / 2.0) / f,
            (y + 0.5 - height as f64 / 2.0) / f,
            1.0,
        )
    };
    // z-depth of the nearer wall along a ray: the front wall z = 3, the side wall x = 0.4.
    let depth = |r: DVec3| {
        let side = if r.x > 0.0 { 0.4 / r.x } else { f64::INFINITY };
        3.0f64.min(side)
    };
    let small: Vec<f64> = (0..sw * sh)
        .map(|i| (depth(ray((i % sw) as f64, (i / sw) as f64, sw, sh)) * 1000.0).round() / 1000.0)
        .collect();
    let mut points = Vec::with_capacity(w * h);
    let mut side = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (sx, sy) = (x * sw / w, y * sh / h);
            let z = small[sy * sw + sx];
            let r = ray(x as f64, y as f64, w, h);
            let p = r * z;
            points.push([p.x as f32, p.y as f32, p.z as f32]);
            if r.x * 3.0 > 0.4 + 0.05 {
                side.push(y * w + x);
            }
        }
    }
    let n = points.len();
    (
        Pointmap::new(w as u32, h as u32, points, vec![10.0; n]).unwrap(),
        side,
    )
}

#[test]
fn a_wall_at_a_grazing_angle_in_quantised_depth_is_one_region() {
    let (map, side) = quantised_corner();
    // Quantisation roughens the map but is not noise.
    assert!(
        relative_noise(&map) < NOISY_ABOVE,
        "{}",
        relative_noise(&map)
    );
    let regions = planes_from_pointmap(&map).unwrap().regions;
    let best = regions
        .iter()
        .map(|r| {
            let inside = r
                .pixels
                .iter()
                .filter(|&&p| side.binary_search(&(p as usize)).is_ok())
                .count();
            (inside, r.kind)
        })
        .max()
        .unwrap();
    // One region holds most of the side wall (the stencil's normals on the stairs
    // swing by tens of degrees, and the wall fell apart into strips, all dropped).
    assert_eq!(best.1, PlaneKind::Wall);
    assert!(
        best.0 as f64 > 0.8 * side.len() as f64,
        "{} of the side wall's {} pixels in one region",
        best.0,
        side.len()
    );
}

#[test]
fn bad_pointmaps_are_errors() {
    let mut map = wall_and_floor(32, 24);
    map.points[5] = [f32::NAN, 0.0, 1.0];
    assert!(
        planes_from_pointmap(&map)
            .unwrap_err()
            .to_string()
            .contains("NaN")
    );
    let tiny = Pointmap::new(3, 3, vec![[0.0, 0.0, 1.0]; 9], vec![10.0; 9]).unwrap();
    assert!(
        planes_from_pointmap(&tiny)
            .unwrap_err()
            .to_string()
            .contains("too small")
    );
}
