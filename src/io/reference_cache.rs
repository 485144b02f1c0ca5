//! The reference pipeline's cached f1/f2 outputs (REFERENCE.md), one folder per room:
//!
//! - `dust3r_output.npz`: `pts3d` (N, H, W, 3) float, the fused pointmaps in the world
//!   frame (OpenCV camera axes, the scene's unit); `poses` (N, 4, 4) camera-to-world;
//!   `confidence` (N, H, W) bool (DUSt3R's confidence above 3).
//! - `plane_detection.json`: per image id `"0"`…`"N-1"`: `plane` (walls), `floor` and
//!   `ceiling` boxes `[x1, y1, x2, y2, score, class]` in photo pixels (1280×720 for
//!   Structured3D; class 0 wall, 1 floor, 2 ceiling), `commons` `[lc, rc, lb, rb]` (where
//!   neighbouring walls meet) and `line` `[m, b, score]` (x = m·y + b).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::limits::{MAX_DETECTIONS_PER_IMAGE, MAX_VIEWS, check_count};
use super::npz::Npz;
use crate::geom::Pose;
use crate::model::{
    DETECTIONS_FILE, DetectionBox, ImageDetections, POINTMAPS_FILE, PlaneKind, Pointmap,
    ReferenceCache,
};
use crate::{Error, Result};

/// Confidence given to pixels the cache marks confident (DUSt3R's scale, above
/// [`MIN_CONFIDENCE`](crate::model::MIN_CONFIDENCE)); the others get 1.
pub const CONFIDENT: f32 = 10.0;

/// The folder of a cache given as the folder or as one of its two files.
pub fn cache_dir(path: &Path) -> PathBuf {
    let is_cache_file = path
        .file_name()
        .is_some_and(|n| n == POINTMAPS_FILE || n == DETECTIONS_FILE);
    match (is_cache_file, path.parent()) {
        (true, Some(parent)) => parent.to_path_buf(),
        _ => path.to_path_buf(),
    }
}

#[derive(Deserialize)]
struct RawImage {
    #[serde(default)]
    plane: Vec<Vec<f64>>,
    #[serde(default)]
    floor: Vec<Vec<f64>>,
    #[serde(default)]
    ceiling: Vec<Vec<f64>>,
    #[serde(default)]
    commons: Vec<Vec<f64>>,
    #[serde(default)]
    line: Vec<Vec<f64>>,
}

fn fixed<const N: usize>(path: &Path, what: &str, values: &[f64]) -> Result<[f64; N]> {
    let array: [f64; N] = values.try_into().map_err(|_| {
        Error::format(
            path,
            format!("{what}: expected {N} numbers, found {}", values.len()),
        )
    })?;
    if array.iter().any(|v| !v.is_finite()) {
        return Err(Error::format(
            path,
            format!("{what}: {array:?} is not finite"),
        ));
    }
    Ok(array)
}

fn parse_box(path: &Path, what: &str, values: &[f64], list: PlaneKind) -> Result<DetectionBox> {
    let [x1, y1, x2, y2, score, class] = fixed::<6>(path, what, values)?;
    let kind = match class as i64 {
        0 => PlaneKind::Wall,
        1 => PlaneKind::Floor,
        2 => PlaneKind::Ceiling,
        _ => {
            return Err(Error::format(
                path,
                format!("{what}: class {class}; expected 0 (wall), 1 (floor) or 2 (ceiling)"),
            ));
        }
    };
    if kind != list {
        return Err(Error::format(
            path,
            format!(
                "{what}: class {class} ({}) in the {} list",
                kind.name(),
                list.name()
            ),
        ));
    }
    if x2 <= x1 || y2 <= y1 {
        return Err(Error::format(
            path,
            format!("{what}: [{x1}, {y1}, {x2}, {y2}] is empty (expected x1 < x2, y1 < y2)"),
        ));
    }
    Ok(DetectionBox {
        rect_px: [x1, y1, x2, y2],
        score,
        kind,
    })
}

/// Reads `plane_detection.json`: the images `"0"`…`"N-1"`, in order.
pub fn read_detections(path: &Path) -> Result<Vec<ImageDetections>> {
    parse_detections(path, &super::read_file(path)?)
}

/// Parses the bytes of a `plane_detection.json` (the content of the file at `path`, which
/// names it in errors), as [`read_detections`] does.
pub fn parse_detections(path: &Path, bytes: &[u8]) -> Result<Vec<ImageDetections>> {
    let raw: BTreeMap<String, RawImage> = super::parse_json(path, bytes)?;
    check_count(path, "images", raw.len(), MAX_VIEWS)?;
    let mut by_index = BTreeMap::new();
    for (id, image) in raw {
        let index: usize = id.parse().map_err(|_| {
            Error::format(
                path,
                format!("image id {id:?} is not a number (expected \"0\", \"1\", …)"),
            )
        })?;
        for (list, what) in [
            (&image.plane, "wall boxes"),
            (&image.floor, "floor boxes"),
            (&image.ceiling, "ceiling boxes"),
            (&image.commons, "junctions"),
            (&image.line, "lines"),
        ] {
            check_count(
                path,
                &format!("{what} in image {id}"),
                list.len(),
                MAX_DETECTIONS_PER_IMAGE,
            )?;
        }
        let mut boxes = Vec::new();
        for (list, kind) in [
            (&image.plane, PlaneKind::Wall),
            (&image.floor, PlaneKind::Floor),
            (&image.ceiling, PlaneKind::Ceiling),
        ] {
            for (k, values) in list.iter().enumerate() {
                let name = match kind {
                    PlaneKind::Wall => "plane",
                    other => other.name(),
                };
                boxes.push(parse_box(
                    path,
                    &format!("image {id}, {name}[{k}]"),
                    values,
                    kind,
                )?);
            }
        }
        let commons = image
            .commons
            .iter()
            .enumerate()
            .map(|(k, v)| fixed::<4>(path, &format!("image {id}, commons[{k}]"), v))
            .collect::<Result<_>>()?;
        let lines = image
            .line
            .iter()
            .enumerate()
            .map(|(k, v)| fixed::<3>(path, &format!("image {id}, line[{k}]"), v))
            .collect::<Result<_>>()?;
        by_index.insert(
            index,
            ImageDetections {
                boxes,
                commons,
                lines,
            },
        );
    }
    if let Some(missing) = (0..by_index.len()).find(|i| !by_index.contains_key(i)) {
        return Err(Error::format(
            path,
            format!(
                "{} image(s) but no image \"{missing}\" (expected ids 0…{})",
                by_index.len(),
                by_index.len().saturating_sub(1)
            ),
        ));
    }
    Ok(by_index.into_values().collect())
}

/// Reads `dust3r_output.npz`: (world pointmaps, camera-to-world poses).
pub fn read_pointmaps(path: &Path) -> Result<(Vec<Pointmap>, Vec<Pose>)> {
    pointmaps_from_npz(Npz::open(path)?)
}

/// Parses the bytes of a `dust3r_output.npz` (the content of the file at `path`, which
/// names it in errors), as [`read_pointmaps`] does.
pub fn parse_pointmaps(path: &Path, bytes: &[u8]) -> Result<(Vec<Pointmap>, Vec<Pose>)> {
    pointmaps_from_npz(Npz::from_bytes(path, bytes)?)
}

fn pointmaps_from_npz<R: std::io::Read + std::io::Seek>(
    mut npz: Npz<R>,
) -> Result<(Vec<Pointmap>, Vec<Pose>)> {
    let path = &npz.path().to_path_buf();
    let (points_shape, points) = npz.required("pts3d")?;
    let (pose_shape, poses) = npz.required("poses")?;
    let (conf_shape, confidence) = npz.required("confidence")?;
    let [n, h, w, 3] = points_shape[..] else {
        return Err(Error::format(
            path,
            format!("pts3d must have shape (N, H, W, 3), found {points_shape:?}"),
        ));
    };
    if pose_shape != [n, 4, 4] {
        return Err(Error::format(
            path,
            format!("poses must have shape ({n}, 4, 4), found {pose_shape:?}"),
        ));
    }
    if conf_shape != [n, h, w] {
        return Err(Error::format(
            path,
            format!("confidence must have shape ({n}, {h}, {w}), found {conf_shape:?}"),
        ));
    }
    if n < 1 || w < 1 || h < 1 {
        return Err(Error::format(
            path,
            format!("pts3d {points_shape:?} is empty"),
        ));
    }
    check_count(path, "views", n as usize, MAX_VIEWS)?;
    let pixels = (h * w) as usize;
    let mut maps = Vec::with_capacity(n as usize);
    let mut world_from_cam = Vec::with_capacity(n as usize);
    for v in 0..n as usize {
        let xyz = &points[v * pixels * 3..(v + 1) * pixels * 3];
        let map = Pointmap::new(
            w as u32,
            h as u32,
            xyz.chunks_exact(3)
                .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
                .collect(),
            confidence[v * pixels..(v + 1) * pixels]
                .iter()
                .map(|&c| if c != 0.0 { CONFIDENT } else { 1.0 })
                .collect(),
        )?;
        map.check_finite(&format!("{}: view {v}", path.display()))?;
        maps.push(map);
        let m = &poses[v * 16..(v + 1) * 16];
        let rows = [
            [m[0], m[1], m[2], m[3]],
            [m[4], m[5], m[6], m[7]],
            [m[8], m[9], m[10], m[11]],
            [m[12], m[13], m[14], m[15]],
        ];
        world_from_cam.push(
            Pose::from_rows(&rows).map_err(|e| Error::format(path, format!("poses[{v}]: {e}")))?,
        );
    }
    Ok((maps, world_from_cam))
}

/// Reads a cache folder (or either of its files): both files are needed and must agree
/// on the number of views.
pub fn read_reference_cache(path: &Path) -> Result<ReferenceCache> {
    let dir = cache_dir(path);
    let pointmaps = dir.join(POINTMAPS_FILE);
    let detections_path = dir.join(DETECTIONS_FILE);
    for file in [&pointmaps, &detections_path] {
        if !file.is_file() {
            return Err(Error::format(
                file.clone(),
                format!(
                    "missing: a reference cache needs both {POINTMAPS_FILE} (f2) and {DETECTIONS_FILE} (f1) in {}",
                    dir.display()
                ),
            ));
        }
    }
    let (points_world, world_from_cam) = read_pointmaps(&pointmaps)?;
    let detections = read_detections(&detections_path)?;
    if detections.len() != points_world.len() {
        return Err(Error::format(
            detections_path,
            format!(
                "{} image(s), but {POINTMAPS_FILE} has {} view(s)",
                detections.len(),
                points_world.len()
            ),
        ));
    }
    Ok(ReferenceCache {
        dir,
        points_world,
        world_from_cam,
        detections,
    })
}

/// The regions of every view as NonCuboid's cached boxes (`plane_detection.json`): each
/// region's bounding box in photo pixels (network pixels × `photo_per_network_px`), walls
/// sorted by centre x, floors and ceilings by score (the reference uses the first), and
/// `commons` `[lc, rc, lb, rb]` around each pair of neighbouring walls' shared columns
/// (8 photo pixels either side). Occlusion lines are not known here (`line` is empty).
pub fn detections_json(
    detections: &[crate::model::ViewDetections],
    photo_per_network_px: f64,
) -> serde_json::Value {
    let mut images = serde_json::Map::new();
    for (v, view) in detections.iter().enumerate() {
        let w = view.width.max(1);
        let boxed = |kind: PlaneKind| -> Vec<[f64; 5]> {
            let mut boxes: Vec<[f64; 5]> = view
                .regions
                .iter()
                .filter(|r| r.kind == kind && !r.pixels.is_empty())
                .map(|r| {
                    let (mut x1, mut y1, mut x2, mut y2) = (u32::MAX, u32::MAX, 0, 0);
                    for &i in &r.pixels {
                        let (x, y) = (i % w, i / w);
                        x1 = x1.min(x);
                        y1 = y1.min(y);
                        x2 = x2.max(x + 1);
                        y2 = y2.max(y + 1);
                    }
                    let s = photo_per_network_px;
                    [
                        x1 as f64 * s,
                        y1 as f64 * s,
                        x2 as f64 * s,
                        y2 as f64 * s,
                        r.score as f64,
                    ]
                })
                .collect();
            if kind == PlaneKind::Wall {
                boxes.sort_by(|a, b| (a[0] + a[2]).total_cmp(&(b[0] + b[2])));
            } else {
                boxes.sort_by(|a, b| b[4].total_cmp(&a[4]));
            }
            boxes
        };
        let mut lists = serde_json::Map::new();
        let walls = boxed(PlaneKind::Wall);
        for (name, kind, class) in [
            ("plane", PlaneKind::Wall, 0.0),
            ("floor", PlaneKind::Floor, 1.0),
            ("ceiling", PlaneKind::Ceiling, 2.0),
        ] {
            let list: Vec<serde_json::Value> = boxed(kind)
                .iter()
                .map(|b| serde_json::json!([b[0], b[1], b[2], b[3], b[4], class]))
                .collect();
            lists.insert(name.into(), list.into());
        }
        let margin = 8.0;
        let commons: Vec<serde_json::Value> = walls
            .windows(2)
            .map(|pair| {
                let (a, b) = (pair[0][2].min(pair[1][0]), pair[0][2].max(pair[1][0]));
                serde_json::json!([
                    (a - margin).max(0.0),
                    b + margin,
                    (a - margin).max(0.0),
                    b + margin
                ])
            })
            .collect();
        lists.insert("commons".into(), commons.into());
        lists.insert("line".into(), serde_json::json!([]));
        images.insert(v.to_string(), lists.into());
    }
    serde_json::Value::Object(images)
}
