//! The oracle's f1: the view's plane labels turned into regions that err like NonCuboid's
//! (masks that spill over boundaries, a wall split in two, two walls merged, a small wall
//! missed, an invented region, a wrong kind).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::errors::ErrorModel;
use super::{MIN_REGION_PIXELS, OracleView};
use crate::model::{NO_PLANE, PlaneKind, PlaneRegion, ViewDetections};

const NONE: u32 = u32::MAX;

fn neighbours(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then_some(i.wrapping_sub(1)),
        (x + 1 < w).then_some(i + 1),
        (y > 0).then_some(i.wrapping_sub(w)),
        (y + 1 < h).then_some(i + w),
    ]
    .into_iter()
    .flatten()
}

/// The detector's regions for `view` under `model`, drawing from `rng`.
pub(super) fn detect(
    view: &OracleView,
    model: &ErrorModel,
    rng: &mut ChaCha8Rng,
) -> ViewDetections {
    let (w, h) = (
        view.intrinsics.width as usize,
        view.intrinsics.height as usize,
    );
    let n = w * h;
    let mut labels = view.labels.clone();
    // Boundary pixels that take a neighbour's label.
    if model.boundary_flip_prob > 0.0 {
        for (i, label) in labels.iter_mut().enumerate() {
            let here = view.labels[i];
            if here == NO_PLANE {
                continue;
            }
            let other = neighbours(i, w, h)
                .map(|j| view.labels[j])
                .find(|&l| l != here);
            if let Some(other) = other
                && other != NO_PLANE
                && rng.random_bool(model.boundary_flip_prob)
            {
                *label = other;
            }
        }
    }
    // Masks that spill over their boundary into whatever lies next to them.
    if model.mask_spill_px >= 1.0 {
        for label in 0..view.kinds.len() as u16 {
            if !rng.random_bool(0.5) {
                continue;
            }
            let steps = rng.random_range(1.0..=model.mask_spill_px).round() as usize;
            for _ in 0..steps {
                let grow: Vec<usize> = (0..n)
                    .filter(|&i| {
                        labels[i] != label && neighbours(i, w, h).any(|j| labels[j] == label)
                    })
                    .collect();
                for i in grow {
                    labels[i] = label;
                }
            }
        }
    }
    // Groups of labels reported as one region: two touching walls merged.
    let mut group: Vec<usize> = (0..view.kinds.len()).collect();
    if model.merge_prob > 0.0 {
        let mut contacts = std::collections::BTreeMap::<(u16, u16), usize>::new();
        for (i, &a) in labels.iter().enumerate() {
            if a == NO_PLANE || view.kinds[a as usize] != PlaneKind::Wall {
                continue;
            }
            for j in neighbours(i, w, h) {
                let b = labels[j];
                if b != NO_PLANE && b > a && view.kinds[b as usize] == PlaneKind::Wall {
                    *contacts.entry((a, b)).or_default() += 1;
                }
            }
        }
        for ((a, b), count) in contacts {
            let (a, b) = (a as usize, b as usize);
            if count >= 10 && group[a] == a && group[b] == b && rng.random_bool(model.merge_prob) {
                group[b] = a;
            }
        }
    }
    let mut owner: Vec<u32> = labels
        .iter()
        .map(|&l| {
            if l == NO_PLANE {
                NONE
            } else {
                group[l as usize] as u32
            }
        })
        .collect();
    let mut kinds: Vec<PlaneKind> = view.kinds.clone();
    // An invented region over whatever is there.
    if model.false_region_prob > 0.0 && rng.random_bool(model.false_region_prob) {
        let (bw, bh) = (
            (rng.random_range(0.15..0.35) * w as f64) as usize,
            (rng.random_range(0.15..0.4) * h as f64) as usize,
        );
        let (x0, y0) = (
            rng.random_range(0..w - bw.min(w - 1)),
            rng.random_range(0..h - bh.min(h - 1)),
        );
        let id = kinds.len() as u32;
        kinds.push(match rng.random_range(0..5) {
            0 => PlaneKind::Floor,
            1 => PlaneKind::Ceiling,
            _ => PlaneKind::Wall,
        });
        for y in y0..(y0 + bh).min(h) {
            for x in x0..(x0 + bw).min(w) {
                owner[y * w + x] = id;
            }
        }
    }
    let mut by_owner: Vec<Vec<u32>> = vec![Vec::new(); kinds.len()];
    for (i, &o) in owner.iter().enumerate() {
        if o != NONE {
            by_owner[o as usize].push(i as u32);
        }
    }
    let invented = view.kinds.len();
    let mut regions = Vec::new();
    for (label, pixels) in by_owner.into_iter().enumerate() {
        if pixels.len() < MIN_REGION_PIXELS {
            continue;
        }
        let small = (pixels.len() as f64) < model.small_region_px;
        let miss = if small {
            model.miss_small_prob
        } else {
            model.miss_prob
        };
        if miss > 0.0 && rng.random_bool(miss) {
            continue;
        }
        let mut kind = kinds[label];
        let score = if label >= invented {
            rng.random_range(0.5..0.7)
        } else {
            (1.0 - model.score_drop * rng.random::<f64>()) as f32
        };
        if model.wrong_kind_prob > 0.0 && label < invented && rng.random_bool(model.wrong_kind_prob)
        {
            kind = match kind {
                PlaneKind::Wall if rng.random_bool(0.5) => PlaneKind::Floor,
                PlaneKind::Wall => PlaneKind::Ceiling,
                PlaneKind::Floor | PlaneKind::Ceiling => PlaneKind::Wall,
            };
        }
        let split =
            kind == PlaneKind::Wall && model.split_prob > 0.0 && rng.random_bool(model.split_prob);
        if split {
            let (lo, hi) = pixels.iter().fold((u32::MAX, 0), |(lo, hi), &p| {
                let x = p % w as u32;
                (lo.min(x), hi.max(x))
            });
            let cut = lo + ((hi - lo) as f64 * rng.random_range(0.35..0.65)) as u32;
            let (left, right): (Vec<u32>, Vec<u32>) =
                pixels.iter().partition(|&&p| p % (w as u32) < cut);
            for part in [left, right] {
                if part.len() >= MIN_REGION_PIXELS {
                    regions.push(PlaneRegion {
                        id: regions.len(),
                        kind,
                        score,
                        pixels: part,
                        outside_boxes: false,
                    });
                }
            }
        } else {
            regions.push(PlaneRegion {
                id: regions.len(),
                kind,
                score,
                pixels,
                outside_boxes: false,
            });
        }
    }
    ViewDetections {
        width: view.intrinsics.width,
        height: view.intrinsics.height,
        regions,
    }
}

/// What NonCuboid's detector gives for `view` under `model`, drawing from `rng`: a box with
/// a class and a score per plane (the extent of its pixels, with each edge off by
/// [`ErrorModel::box_corner_frac`] of the box's size), errs as the mask detector does
/// (walls merged into one box, a wall split in two, missed planes, wrong classes) and
/// invents boxes whose scores come from the same draw as the real ones' (a score does not
/// tell them apart). Boxes are in network pixels (`[x1, y1, x2, y2]`, x2 and y2 one past
/// the last pixel), clipped to the image; the pipeline turns them into regions on the
/// view's pointmap as it does the real detector's.
pub(super) fn detect_boxes(
    view: &OracleView,
    model: &ErrorModel,
    rng: &mut ChaCha8Rng,
) -> Vec<([f64; 4], PlaneKind, f32)> {
    let (w, h) = (
        view.intrinsics.width as usize,
        view.intrinsics.height as usize,
    );
    let planes = view.kinds.len();
    // Each plane's pixel extent and pixel count.
    let mut extent = vec![(usize::MAX, usize::MAX, 0usize, 0usize, 0usize); planes];
    for (i, &l) in view.labels.iter().enumerate() {
        if l == NO_PLANE {
            continue;
        }
        let (x, y) = (i % w, i / w);
        let e = &mut extent[l as usize];
        *e = (
            e.0.min(x),
            e.1.min(y),
            e.2.max(x + 1),
            e.3.max(y + 1),
            e.4 + 1,
        );
    }
    // Walls that touch in the image, reported as one box.
    let mut group: Vec<usize> = (0..planes).collect();
    if model.merge_prob > 0.0 {
        let mut contacts = std::collections::BTreeMap::<(u16, u16), usize>::new();
        for (i, &a) in view.labels.iter().enumerate() {
            if a == NO_PLANE || view.kinds[a as usize] != PlaneKind::Wall {
                continue;
            }
            for j in neighbours(i, w, h) {
                let b = view.labels[j];
                if b != NO_PLANE && b > a && view.kinds[b as usize] == PlaneKind::Wall {
                    *contacts.entry((a, b)).or_default() += 1;
                }
            }
        }
        for ((a, b), count) in contacts {
            let (a, b) = (a as usize, b as usize);
            if count >= 10 && group[a] == a && group[b] == b && rng.random_bool(model.merge_prob) {
                group[b] = a;
                let (ea, eb) = (extent[a], extent[b]);
                extent[a] = (
                    ea.0.min(eb.0),
                    ea.1.min(eb.1),
                    ea.2.max(eb.2),
                    ea.3.max(eb.3),
                    ea.4 + eb.4,
                );
            }
        }
    }
    let score = |rng: &mut ChaCha8Rng| (1.0 - model.score_drop * rng.random::<f64>()) as f32;
    let jitter = |rng: &mut ChaCha8Rng, rect: [f64; 4]| -> [f64; 4] {
        let (bw, bh) = (rect[2] - rect[0], rect[3] - rect[1]);
        let mut normal = || {
            // Box–Muller: one N(0, 1) draw.
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let s = model.box_corner_frac;
        let (mut x1, mut y1, mut x2, mut y2) = (
            rect[0] + normal() * s * bw,
            rect[1] + normal() * s * bh,
            rect[2] + normal() * s * bw,
            rect[3] + normal() * s * bh,
        );
        if x2 < x1 {
            std::mem::swap(&mut x1, &mut x2);
        }
        if y2 < y1 {
            std::mem::swap(&mut y1, &mut y2);
        }
        [
            x1.clamp(0.0, w as f64),
            y1.clamp(0.0, h as f64),
            x2.clamp(0.0, w as f64),
            y2.clamp(0.0, h as f64),
        ]
    };
    let mut boxes = Vec::new();
    for label in 0..planes {
        let (x0, y0, x1, y1, count) = extent[label];
        if group[label] != label || count < MIN_REGION_PIXELS {
            continue;
        }
        let small = (count as f64) < model.small_region_px;
        let miss = if small {
            model.miss_small_prob
        } else {
            model.miss_prob
        };
        if miss > 0.0 && rng.random_bool(miss) {
            continue;
        }
        let mut kind = view.kinds[label];
        if model.wrong_kind_prob > 0.0 && rng.random_bool(model.wrong_kind_prob) {
            kind = match kind {
                PlaneKind::Wall if rng.random_bool(0.5) => PlaneKind::Floor,
                PlaneKind::Wall => PlaneKind::Ceiling,
                PlaneKind::Floor | PlaneKind::Ceiling => PlaneKind::Wall,
            };
        }
        let rect = [x0 as f64, y0 as f64, x1 as f64, y1 as f64];
        let split =
            kind == PlaneKind::Wall && model.split_prob > 0.0 && rng.random_bool(model.split_prob);
        let parts = if split {
            let cut = rect[0] + (rect[2] - rect[0]) * rng.random_range(0.35..0.65);
            vec![
                [rect[0], rect[1], cut, rect[3]],
                [cut, rect[1], rect[2], rect[3]],
            ]
        } else {
            vec![rect]
        };
        for part in parts {
            let rect = jitter(rng, part);
            let s = score(rng);
            boxes.push((rect, kind, s));
        }
    }
    // An invented box over whatever is there, scored like a real one.
    if model.false_region_prob > 0.0 && rng.random_bool(model.false_region_prob) {
        let (bw, bh) = (
            rng.random_range(0.15..0.35) * w as f64,
            rng.random_range(0.15..0.4) * h as f64,
        );
        let (x0, y0) = (
            rng.random_range(0.0..(w as f64 - bw).max(1.0)),
            rng.random_range(0.0..(h as f64 - bh).max(1.0)),
        );
        let kind = match rng.random_range(0..5) {
            0 => PlaneKind::Floor,
            1 => PlaneKind::Ceiling,
            _ => PlaneKind::Wall,
        };
        let s = score(rng);
        boxes.push(([x0, y0, x0 + bw, y0 + bh], kind, s));
    }
    boxes
}
