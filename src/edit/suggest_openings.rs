//! Doors and windows suggested from a view's sensor depth (Structured3D `depth.png`, or
//! a depth network later): where the depth a photo measured runs beyond a layout wall's
//! plane over a door- or window-sized rectangle, an [`Opening`] is offered, for the user
//! to accept (as an [`crate::model::Edit::AddOpening`]) or reject; none is ever added
//! by itself.
//!
//! Per view, every pointmap pixel's ray (the run's camera) is cast onto the layout's
//! walls ([`first_wall_hit`]), giving the wall's z-depth in run units; the sensor depth
//! at the same photo pixel is in metres. Their median ratio over the view is its metres
//! per run unit (furniture in front and recesses behind are the minority of a wall's
//! pixels). A pixel is *beyond* its wall when the sensor sees more than
//! [`BEYOND_M`] (or [`BEYOND_SHARE`] of its depth) past the wall's plane. Each wall is a
//! grid of cells ([`CELLS_UP_A_WALL`] from floor to ceiling); a cell is beyond when most
//! of its pixels, over all views, are. A 4-connected set of beyond cells that fills most
//! of its bounding rectangle is a door when it stands on the floor and is door-sized, a
//! window when its sill is above the floor and it is window-sized ([`DOOR_SIZE_M`],
//! [`WINDOW_SIZE_M`]); anything else (a whole wall off its plane, a sliver) is no
//! suggestion.

use std::collections::VecDeque;

use super::opening_draw::first_wall_hit;
use crate::model::{
    DepthMap, DoorSwing, Layout, NetworkGeometry, Opening, OpeningKind, ViewPlanes, WallGeometry,
    WallRef, wall_ref_of,
};

/// A view's sensor depth as the suggestions read it.
#[derive(Clone, Copy, Debug)]
pub struct ViewDepth<'a> {
    /// The view's index (as in [`ViewPlanes::view`]).
    pub view: usize,
    /// Its depth at the photo's resolution (z-depth, metres; 0 = none).
    pub depth: &'a DepthMap,
    /// How the photo became the network's (pointmap's) image.
    pub network: NetworkGeometry,
}

/// A suggested opening with what supports it.
#[derive(Clone, Debug, PartialEq)]
pub struct SuggestedOpening {
    /// The opening (its id numbered from 0 in the order found; re-number it to add it).
    pub opening: Opening,
    /// The share of its rectangle's cells where the sensor sees beyond the wall (0–1;
    /// the others are hidden behind furniture or out of the photos).
    pub fill: f64,
    /// The views whose depth saw it beyond the wall.
    pub views: Vec<usize>,
}

/// How far past the wall's plane (metres) the sensor must see for a pixel to be beyond.
pub const BEYOND_M: f64 = 0.06;
/// Or this share of the pixel's depth, when larger (depth errors grow with distance).
pub const BEYOND_SHARE: f64 = 0.012;
/// Pixels whose ray meets its wall at less than this cosine with the wall's normal (some
/// 75° off it) are not read: there a wall's small error is a large depth difference.
pub const MIN_FACING: f64 = 0.1;
/// Samples within this of a wall's depth surface fit it ([`wall_surfaces`]), metres.
pub const SURFACE_INLIER_M: f64 = 0.05;
/// The first fit's window about the layout's plane, and the most a fit may move a wall's
/// surface, metres.
pub const SURFACE_START_M: f64 = 0.2;
/// Cells from floor to ceiling of every wall's grid.
pub const CELLS_UP_A_WALL: usize = 60;
/// A door's (width, height) range, metres.
pub const DOOR_SIZE_M: ((f64, f64), (f64, f64)) = ((0.55, 2.2), (1.6, 2.7));
/// A window's (width, height) range, metres.
pub const WINDOW_SIZE_M: ((f64, f64), (f64, f64)) = ((0.3, 3.5), (0.3, 2.4));
/// A rectangle must be at least this full of beyond or hidden cells (the rest show the
/// wall on its plane).
const MIN_FILL: f64 = 0.9;
/// And at least this share of it beyond.
const MIN_BEYOND_SHARE: f64 = 0.35;

/// What a wall cell shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cell {
    /// The sensor sees past the wall's plane there.
    Beyond,
    /// The wall on its plane.
    Wall,
    /// Nothing of the wall: furniture in front of it, or no photo sees it.
    Hidden,
}
/// A door's bottom lies within this of the floor (metres); a window's above it.
const FLOOR_SLACK_M: f64 = 0.12;

struct WallGrid {
    wall: WallRef,
    geometry: WallGeometry,
    cell: f64,
    columns: usize,
    seen: Vec<u32>,
    beyond: Vec<u32>,
    /// Pixels whose sensor depth is short of the wall (furniture in front of it).
    front: Vec<u32>,
    views: Vec<Vec<usize>>,
}

/// The layout's walls with their references.
fn walls_of(layout: &Layout) -> Vec<(WallRef, WallGeometry)> {
    layout
        .planes
        .iter()
        .filter_map(|p| Some((wall_ref_of(p)?, p.wall?)))
        .collect()
}

/// One pixel's wall hit and sensor depth: (wall index, along, height, wall z-depth in
/// run units, sensor z-depth in metres).
type PixelSample = (usize, f64, f64, f64, f64);

fn samples_of_view(
    layout: &Layout,
    walls: &[(WallRef, WallGeometry)],
    planes: &ViewPlanes,
    depth: &ViewDepth,
) -> Vec<PixelSample> {
    let k = &planes.intrinsics;
    let origin = planes.world_from_cam.translation;
    let normals: Vec<glam::DVec3> = walls
        .iter()
        .map(|(_, w)| {
            layout.world_from_layout.transform_vector(glam::DVec3::new(
                -w.direction.y,
                0.0,
                w.direction.x,
            ))
        })
        .collect();
    let mut out = Vec::new();
    for row in 0..k.height {
        for column in 0..k.width {
            let ray_cam = k.pixel_ray(column, row);
            let direction = planes.world_from_cam.transform_vector(ray_cam);
            let Some(hit) = first_wall_hit(layout, walls, origin, direction) else {
                continue;
            };
            // The pointmap pixel's place in the photo (the network image may be the
            // photo resized to another resolution than the pointmap's).
            let (u, v) = depth.network.to_photo(
                (column as f64 + 0.5) * depth.network.width as f64 / k.width as f64,
                (row as f64 + 0.5) * depth.network.height as f64 / k.height as f64,
            );
            let (x, y) = (u.floor(), v.floor());
            if x < 0.0 || y < 0.0 || x >= depth.depth.width as f64 || y >= depth.depth.height as f64
            {
                continue;
            }
            let index = y as usize * depth.depth.width as usize + x as usize;
            let Some(&sensor) = depth.depth.depth_m.get(index) else {
                continue;
            };
            if sensor <= 0.0 || !sensor.is_finite() {
                continue;
            }
            let wall = walls.iter().position(|(r, _)| *r == hit.wall).unwrap_or(0);
            // At a grazing angle a wall's small error is a large depth difference.
            let facing = normals[wall].dot(direction.normalize()).abs();
            if facing < MIN_FACING {
                continue;
            }
            // The ray's z component is 1 in the camera: its parameter is the z-depth.
            out.push((wall, hit.along, hit.height, hit.ray_t, sensor as f64));
        }
    }
    out
}

/// Per wall, the sensor's depth surface relative to the layout's plane, as a view sees it:
/// `sensor − scale · wall depth ≈ a + b · along + c · height` (metres; along and height in
/// run units), fitted by least squares to the samples within [`SURFACE_INLIER_M`] of the
/// fit, three times, from [`surface_start`]. A wall a little off in position or turn (a realistic run's) is
/// then compared with the surface the sensor saw, and an opening is what departs from it
/// locally. A fit that holds under half of the wall's samples, or that moves it by more
/// than [`SURFACE_START_M`] anywhere over the samples, is not taken (`[0, 0, 0]`): the
/// wall is then mostly hidden (furniture) or mostly open, and its own plane is the best
/// guess.
fn wall_surfaces(samples: &[PixelSample], walls: usize, metres_per_unit: f64) -> Vec<[f64; 3]> {
    let mut by_wall: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); walls];
    for &(wall, along, height, wall_z, sensor_m) in samples {
        by_wall[wall].push((along, height, sensor_m - wall_z * metres_per_unit));
    }
    by_wall
        .iter()
        .map(|points| {
            if points.len() < 50 {
                return [0.0; 3];
            }
            let at = |m: &[f64; 3], along: f64, height: f64| m[0] + m[1] * along + m[2] * height;
            let Some(start) = surface_start(points.iter().map(|p| p.2)) else {
                return [0.0; 3];
            };
            let mut model = [start, 0.0, 0.0];
            let mut inliers = 0usize;
            for _ in 0..3 {
                let mut normal = glam::DMat3::ZERO;
                let mut right = glam::DVec3::ZERO;
                inliers = 0;
                for &(along, height, residual) in points {
                    if (residual - at(&model, along, height)).abs() > SURFACE_INLIER_M {
                        continue;
                    }
                    inliers += 1;
                    let x = glam::DVec3::new(1.0, along, height);
                    normal += glam::DMat3::from_cols(x * x.x, x * x.y, x * x.z);
                    right += x * residual;
                }
                if normal.determinant().abs() < 1e-12 {
                    return [0.0; 3];
                }
                model = (normal.inverse() * right).to_array();
            }
            let largest = points
                .iter()
                .map(|&(along, height, _)| at(&model, along, height).abs())
                .fold(0.0, f64::max);
            if 2 * inliers < points.len() || largest > SURFACE_START_M {
                return [0.0; 3];
            }
            model
        })
        .collect()
}

/// Where a wall's depth surface fit starts: of the clusters of residuals (sensor less
/// layout depth, metres) within [`SURFACE_START_M`] of the layout's plane that hold at
/// least a sixth of them, the one nearest the plane, at its median. A door filling most
/// of a short wall is a cluster 0.1 m or so behind the wall's own: the wall's is taken.
fn surface_start(residuals: impl Iterator<Item = f64>) -> Option<f64> {
    const BIN_M: f64 = 0.02;
    let near: Vec<f64> = residuals.filter(|r| r.abs() < SURFACE_START_M).collect();
    let bins = (2.0 * SURFACE_START_M / BIN_M).ceil() as usize;
    let bin_of = |r: f64| (((r + SURFACE_START_M) / BIN_M) as usize).min(bins - 1);
    let mut counts = vec![0usize; bins];
    for &r in &near {
        counts[bin_of(r)] += 1;
    }
    let centre = |b: usize| -SURFACE_START_M + (b as f64 + 0.5) * BIN_M;
    let peak = (0..bins)
        .filter(|&b| {
            6 * counts[b] >= near.len()
                && (b == 0 || counts[b] >= counts[b - 1])
                && (b + 1 == bins || counts[b] >= counts[b + 1])
        })
        .min_by(|&a, &b| centre(a).abs().total_cmp(&centre(b).abs()))?;
    median(
        near.into_iter()
            .filter(|r| (r - centre(peak)).abs() <= 1.5 * BIN_M)
            .collect(),
    )
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let middle = values.len() / 2;
    values.select_nth_unstable_by(middle, f64::total_cmp);
    Some(values[middle])
}

/// The openings `depths` suggest in `layout`'s walls, seen by the run's cameras `views`
/// (see the module's doc); none where no view has a depth.
pub fn suggest_openings(
    layout: &Layout,
    views: &[ViewPlanes],
    depths: &[ViewDepth],
) -> Vec<SuggestedOpening> {
    let walls = walls_of(layout);
    let mut grids: Vec<WallGrid> = walls
        .iter()
        .map(|(wall, g)| {
            let cell = ((g.height.1 - g.height.0) / CELLS_UP_A_WALL as f64).max(1e-9);
            let columns = (g.length() / cell).ceil().max(1.0) as usize;
            let cells = columns * CELLS_UP_A_WALL;
            WallGrid {
                wall: *wall,
                geometry: *g,
                cell,
                columns,
                seen: vec![0; cells],
                beyond: vec![0; cells],
                front: vec![0; cells],
                views: vec![Vec::new(); cells],
            }
        })
        .collect();
    let mut scales = Vec::new();
    for depth in depths {
        let Some(planes) = views.iter().find(|p| p.view == depth.view) else {
            continue;
        };
        let samples = samples_of_view(layout, &walls, planes, depth);
        let Some(metres_per_unit) = median(samples.iter().map(|s| s.4 / s.3).collect()) else {
            continue;
        };
        scales.push(metres_per_unit);
        let surfaces = wall_surfaces(&samples, walls.len(), metres_per_unit);
        for (wall, along, height, wall_z, sensor_m) in samples {
            let grid = &mut grids[wall];
            let column = ((along / grid.cell) as usize).min(grid.columns - 1);
            let row = ((height / grid.cell) as usize).min(CELLS_UP_A_WALL - 1);
            let cell = row * grid.columns + column;
            grid.seen[cell] += 1;
            let [a, b, c] = surfaces[wall];
            let past_m = sensor_m - wall_z * metres_per_unit - (a + b * along + c * height);
            let margin = BEYOND_M.max(BEYOND_SHARE * sensor_m);
            if past_m > margin {
                grid.beyond[cell] += 1;
                if !grid.views[cell].contains(&depth.view) {
                    grid.views[cell].push(depth.view);
                }
            } else if past_m < -margin {
                grid.front[cell] += 1;
            }
        }
    }
    let Some(metres_per_unit) = median(scales) else {
        return Vec::new();
    };
    let mut suggestions: Vec<SuggestedOpening> = Vec::new();
    for grid in &grids {
        for found in rectangles_of(grid, metres_per_unit) {
            suggestions.push(SuggestedOpening {
                opening: Opening {
                    id: suggestions.len(),
                    ..found.opening
                },
                ..found
            });
        }
    }
    suggestions
}

/// The door- and window-like rectangles of beyond cells in one wall's grid.
fn rectangles_of(grid: &WallGrid, metres_per_unit: f64) -> Vec<SuggestedOpening> {
    let (columns, rows) = (grid.columns, CELLS_UP_A_WALL);
    let measured: Vec<bool> = (0..columns * rows)
        .map(|c| grid.seen[c] > 0 && 2 * grid.beyond[c] > grid.seen[c])
        .collect();
    // One pass of closing: a cell whose eight neighbours are at least five beyond is
    // beyond (a rectangle broken up by a few cells of noise is whole again).
    let beyond: Vec<bool> = (0..columns * rows)
        .map(|cell| {
            if measured[cell] {
                return true;
            }
            let (row, column) = ((cell / columns) as i64, (cell % columns) as i64);
            let around = (-1..=1i64)
                .flat_map(|dr| (-1..=1i64).map(move |dc| (dr, dc)))
                .filter(|&(dr, dc)| (dr, dc) != (0, 0))
                .filter(|&(dr, dc)| {
                    let (r, c) = (row + dr, column + dc);
                    r >= 0
                        && c >= 0
                        && (r as usize) < rows
                        && (c as usize) < columns
                        && measured[r as usize * columns + c as usize]
                })
                .count();
            around >= 5
        })
        .collect();
    let mut taken = vec![false; beyond.len()];
    let mut out = Vec::new();
    for start in 0..beyond.len() {
        if !beyond[start] || taken[start] {
            continue;
        }
        let mut queue = VecDeque::from([start]);
        taken[start] = true;
        let (mut c0, mut c1, mut r0, mut r1) = (columns, 0, rows, 0);
        let mut views: Vec<usize> = Vec::new();
        while let Some(cell) = queue.pop_front() {
            let (row, column) = (cell / columns, cell % columns);
            (c0, c1, r0, r1) = (c0.min(column), c1.max(column), r0.min(row), r1.max(row));
            for v in &grid.views[cell] {
                if !views.contains(v) {
                    views.push(*v);
                }
            }
            let mut next = Vec::with_capacity(4);
            if column > 0 {
                next.push(cell - 1);
            }
            if column + 1 < columns {
                next.push(cell + 1);
            }
            if row > 0 {
                next.push(cell - columns);
            }
            if row + 1 < rows {
                next.push(cell + columns);
            }
            for n in next {
                if beyond[n] && !taken[n] {
                    taken[n] = true;
                    queue.push_back(n);
                }
            }
        }
        let state = |row: usize, column: usize| {
            let i = row * columns + column;
            if beyond[i] {
                Cell::Beyond
            } else if grid.seen[i] == 0 || 2 * grid.front[i] > grid.seen[i] {
                Cell::Hidden
            } else {
                Cell::Wall
            }
        };
        // Its rectangle: most of it beyond, the rest hidden, little of it the wall.
        let cells = (r0..=r1).flat_map(|r| (c0..=c1).map(move |c| (r, c)));
        let (mut beyond_cells, mut wall_cells, mut area) = (0usize, 0usize, 0usize);
        for (r, c) in cells {
            area += 1;
            match state(r, c) {
                Cell::Beyond => beyond_cells += 1,
                Cell::Wall => wall_cells += 1,
                Cell::Hidden => {}
            }
        }
        let fill = beyond_cells as f64 / area as f64;
        if (wall_cells as f64) > (1.0 - MIN_FILL) * area as f64 || fill < MIN_BEYOND_SHARE {
            continue;
        }
        let metres = |cells: usize| cells as f64 * grid.cell * metres_per_unit;
        let (width_m, height_m, bottom_m) = (metres(c1 - c0 + 1), metres(r1 - r0 + 1), metres(r0));
        let within = |((w0, w1), (h0, h1)): ((f64, f64), (f64, f64))| {
            (w0..=w1).contains(&width_m) && (h0..=h1).contains(&height_m)
        };
        let kind = if bottom_m <= FLOOR_SLACK_M && within(DOOR_SIZE_M) {
            OpeningKind::Door
        } else if bottom_m > FLOOR_SLACK_M && within(WINDOW_SIZE_M) {
            OpeningKind::Window
        } else {
            continue;
        };
        let wall_height = grid.geometry.height.1 - grid.geometry.height.0;
        let along = [
            c0 as f64 * grid.cell,
            ((c1 + 1) as f64 * grid.cell).min(grid.geometry.length()),
        ];
        let (sill, head) = match kind {
            OpeningKind::Door => (0.0, ((r1 + 1) as f64 * grid.cell).min(wall_height)),
            _ => (
                r0 as f64 * grid.cell,
                ((r1 + 1) as f64 * grid.cell).min(wall_height),
            ),
        };
        views.sort_unstable();
        out.push(SuggestedOpening {
            opening: Opening {
                id: 0,
                wall: grid.wall,
                kind,
                along,
                sill,
                head,
                swing: (kind == OpeningKind::Door).then_some(DoorSwing::DEFAULT),
            },
            fill,
            views,
        });
    }
    out
}

/// Every view of `room` with a sensor depth, as [`suggest_openings`] reads them; empty
/// when none has one.
pub fn view_depths(room: &crate::model::RoomInput) -> crate::Result<Vec<ViewDepth<'_>>> {
    if room.views.iter().all(|v| v.sensor_depth.is_none()) {
        return Ok(Vec::new());
    }
    let networks = room.network_geometries()?;
    Ok(room
        .views
        .iter()
        .zip(networks)
        .enumerate()
        .filter_map(|(view, (v, network))| {
            Some(ViewDepth {
                view,
                depth: v.sensor_depth.as_ref()?,
                network,
            })
        })
        .collect())
}
