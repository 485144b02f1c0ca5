//! (onnx) The NonCuboid plane detector as an ONNX model: its heads decoded into boxes in
//! photo pixels (REFERENCE.md, "f1: NonCuboid detector").
//!
//! Input `image` float32 (1, 3, 384, 640): the photo resized to 640×360 (bilinear),
//! ImageNet-normalised, zero-padded at the bottom to 384 rows. Outputs at stride 4
//! (1, C, 96, 160): `plane_center` (3: wall, floor, ceiling; logits), `plane_offset` (2),
//! `plane_wh` (2, feature pixels); `plane_params_pixelwise`, `plane_params_instance`,
//! `line_region` and `line_params` may be there and are not used.
//!
//! Decoding: sigmoid on the centre map, a peak is a pixel that is the maximum of its 7×7
//! window, the top 20 peaks over all classes, score thresholds wall/floor/ceiling
//! 0.5/0.3/0.3 (Plane-DUSt3R's), box = (peak + offset ± wh/2) × 4 in the 640×360 input,
//! scaled to the photo (each axis by its own factor); box NMS at IoU 0.5 within a class and 0.9 across classes. The boxes
//! become regions as the reference cache's do ([`crate::infer::reference`]): each box's
//! pixels on its dominant plane of the view's pointmap.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use ort::session::Session;
use ort::value::Tensor;

use super::{OnnxOptions, Port, check_ports, runtime};
use crate::infer::PlaneDetector;
use crate::model::{DetectionBox, PlaneKind, Pointmap, RoomInput, ViewDetections};
use crate::{Error, Result};

/// Input width and height (640×360 padded to 384 rows).
pub const INPUT_SIZE: (u32, u32) = (640, 384);
/// Rows of the photo in the input.
pub const CONTENT_HEIGHT: u32 = 360;
/// Output stride.
pub const STRIDE: f64 = 4.0;
/// Peak window side.
pub const PEAK_WINDOW: usize = 7;
/// Peaks kept.
pub const TOP_PLANES: usize = 20;
/// Score thresholds of walls, floors, ceilings.
pub const THRESHOLDS: [f32; 3] = [0.5, 0.3, 0.3];
/// NMS IoU within a class / across classes.
pub const NMS_IOU: (f64, f64) = (0.5, 0.9);

const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
const STD: [f32; 3] = [0.229, 0.224, 0.225];
const HINT: &str = "Export the NonCuboid detector with its input `image` (1, 3, 384, 640) and heads plane_center, plane_offset, plane_wh (see docs/onnx.md)";

/// The detector, loaded.
pub struct OnnxDetector {
    session: Mutex<Session>,
    path: PathBuf,
}

/// The detector's input for a photo: (3, 384, 640).
pub fn preprocess(photo: &image::RgbImage) -> Vec<f32> {
    let (w, h) = (INPUT_SIZE.0 as usize, INPUT_SIZE.1 as usize);
    let resized = image::imageops::resize(
        photo,
        INPUT_SIZE.0,
        CONTENT_HEIGHT,
        image::imageops::FilterType::Triangle,
    );
    let mut chw = vec![0f32; 3 * w * h];
    for (x, y, p) in resized.enumerate_pixels() {
        for c in 0..3 {
            chw[c * w * h + y as usize * w + x as usize] =
                (p.0[c] as f32 / 255.0 - MEAN[c]) / STD[c];
        }
    }
    chw
}

fn iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = w * h;
    let area = |r: &[f64; 4]| (r[2] - r[0]) * (r[3] - r[1]);
    inter / (area(a) + area(b) - inter).max(1e-12)
}

/// Decodes the heads (each (C, `height`, `width`), row-major) into boxes in the pixels of
/// a `photo_width × photo_height` photo, best first. The photo was stretched to the
/// input's 640×360 content whatever its aspect, so each axis has its own factor.
pub fn decode(
    center_logits: &[f32],
    offset: &[f32],
    wh: &[f32],
    (width, height): (usize, usize),
    (photo_width, photo_height): (u32, u32),
) -> Vec<DetectionBox> {
    let plane = width * height;
    let scores: Vec<f32> = center_logits
        .iter()
        .map(|&l| 1.0 / (1.0 + (-l).exp()))
        .collect();
    let half = PEAK_WINDOW / 2;
    let mut peaks = Vec::new();
    for class in 0..3 {
        let map = &scores[class * plane..(class + 1) * plane];
        for y in 0..height {
            for x in 0..width {
                let s = map[y * width + x];
                if s < THRESHOLDS[class] {
                    continue;
                }
                let is_peak = (y.saturating_sub(half)..(y + half + 1).min(height)).all(|yy| {
                    (x.saturating_sub(half)..(x + half + 1).min(width))
                        .all(|xx| map[yy * width + xx] <= s)
                });
                if is_peak {
                    peaks.push((s, class, x, y));
                }
            }
        }
    }
    peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
    peaks.truncate(TOP_PLANES);
    let to_photo_x = STRIDE * photo_width as f64 / INPUT_SIZE.0 as f64;
    let to_photo_y = STRIDE * photo_height as f64 / CONTENT_HEIGHT as f64;
    let mut kept: Vec<DetectionBox> = Vec::new();
    for (score, class, x, y) in peaks {
        let i = y * width + x;
        let cx = x as f64 + offset[i] as f64;
        let cy = y as f64 + offset[plane + i] as f64;
        let (w, h) = (wh[i] as f64, wh[plane + i] as f64);
        if !(w > 0.0 && h > 0.0) {
            continue;
        }
        let rect = [
            (cx - w / 2.0) * to_photo_x,
            (cy - h / 2.0) * to_photo_y,
            (cx + w / 2.0) * to_photo_x,
            (cy + h / 2.0) * to_photo_y,
        ];
        let kind = [PlaneKind::Wall, PlaneKind::Floor, PlaneKind::Ceiling][class];
        let suppressed = kept.iter().any(|k| {
            let limit = if k.kind == kind { NMS_IOU.0 } else { NMS_IOU.1 };
            iou(&k.rect_px, &rect) > limit
        });
        if !suppressed {
            kept.push(DetectionBox {
                rect_px: rect,
                score: score as f64,
                kind,
            });
        }
    }
    kept
}

impl OnnxDetector {
    /// Loads and checks the model.
    pub fn load(path: &Path, options: &OnnxOptions) -> Result<Self> {
        let runtime = runtime(options.runtime)?;
        let session = runtime.load(path, "detector model", options.provider, None)?;
        check_ports(
            path,
            "detector model",
            "input",
            session.inputs(),
            &[Port::float("image", 4)],
            HINT,
        )?;
        let mut outputs = vec![
            Port::float("plane_center", 4),
            Port::float("plane_offset", 4),
            Port::float("plane_wh", 4),
        ];
        for name in [
            "plane_params_pixelwise",
            "plane_params_instance",
            "line_region",
            "line_params",
        ] {
            outputs.push(Port {
                optional: true,
                ..Port::float(name, 4)
            });
        }
        check_ports(
            path,
            "detector model",
            "output",
            session.outputs(),
            &outputs,
            HINT,
        )?;
        Ok(OnnxDetector {
            session: Mutex::new(session),
            path: path.to_path_buf(),
        })
    }

    /// The boxes of one photo, in its pixels.
    pub fn detect_boxes(&self, photo: &image::RgbImage) -> Result<Vec<DetectionBox>> {
        let (w, h) = (INPUT_SIZE.0 as i64, INPUT_SIZE.1 as i64);
        let input = Tensor::from_array((vec![1, 3, h, w], preprocess(photo)))
            .map_err(|e| Error::Invalid(format!("detector input: {e}")))?;
        let mut session = self
            .session
            .lock()
            .map_err(|_| Error::Invalid("detector model: a previous run panicked".into()))?;
        let outputs = session
            .run(vec![(
                "image",
                ort::session::SessionInputValue::from(input),
            )])
            .map_err(|e| Error::format(&self.path, format!("detector model: {e}")))?;
        let head = |name: &str, channels: i64| -> Result<(Vec<f32>, usize, usize)> {
            let value = outputs.get(name).ok_or_else(|| {
                Error::format(&self.path, format!("detector model: no output `{name}`"))
            })?;
            let (shape, data) = value
                .try_extract_tensor::<f32>()
                .map_err(|e| Error::format(&self.path, format!("detector model: `{name}`: {e}")))?;
            let dims: Vec<i64> = shape.iter().copied().collect();
            if dims.len() != 4 || dims[0] != 1 || dims[1] != channels {
                return Err(Error::format(
                    &self.path,
                    format!(
                        "detector model: `{name}` has shape {dims:?}; expected (1, {channels}, H, W)"
                    ),
                ));
            }
            Ok((data.to_vec(), dims[3] as usize, dims[2] as usize))
        };
        let (center, width, height) = head("plane_center", 3)?;
        let (offset, ow, oh) = head("plane_offset", 2)?;
        let (wh, ww, wh_h) = head("plane_wh", 2)?;
        if (ow, oh) != (width, height) || (ww, wh_h) != (width, height) {
            return Err(Error::format(
                &self.path,
                "detector model: the heads have different sizes",
            ));
        }
        Ok(decode(
            &center,
            &offset,
            &wh,
            (width, height),
            (photo.width(), photo.height()),
        ))
    }
}

/// The detector model's boxes on each photo as f1, turned into regions on the view's own
/// pointmap by [`crate::infer::reference::regions_from_boxes`].
pub struct DetectorBoxes<'a> {
    /// The detector model.
    pub detector: &'a OnnxDetector,
    /// The room whose photos it runs on.
    pub room: &'a RoomInput,
    /// Also the planes the pointmap shows where no box took them (`--unboxed-planes`).
    pub unboxed_planes: bool,
}

impl PlaneDetector for DetectorBoxes<'_> {
    fn detect(&self, view: usize, own_pointmap: &Pointmap) -> Result<ViewDetections> {
        let photo = &self
            .room
            .views
            .get(view)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "room {}: there is no view {view} to detect planes in",
                    self.room.name
                ))
            })?
            .image;
        let boxes = self.detector.detect_boxes(photo)?;
        crate::infer::reference::regions_from_boxes(
            own_pointmap,
            &boxes,
            &self.room.network_geometry(view)?,
            self.unboxed_planes,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_become_boxes_with_suppression() {
        let (w, h) = (20, 10);
        let plane = w * h;
        let mut center = vec![-10.0f32; 3 * plane];
        // A wall peak at (5, 5), a weaker wall next to it (suppressed by the 7×7 window),
        // a floor peak at (15, 8) below the threshold of walls but above the floor's.
        center[5 * w + 5] = 4.0;
        center[5 * w + 7] = 3.0;
        center[plane + 8 * w + 15] = -0.5; // sigmoid 0.38 > 0.3
        let offset = vec![0.0f32; 2 * plane];
        let mut wh = vec![4.0f32; 2 * plane];
        wh[plane..].iter_mut().for_each(|v| *v = 2.0);
        let boxes = decode(&center, &offset, &wh, (w, h), (1280, 720));
        assert_eq!(boxes.len(), 2, "{boxes:?}");
        assert_eq!(boxes[0].kind, PlaneKind::Wall);
        // Centre (5, 5) ± (2, 1) feature px, × 4 stride × 2 (1280 / 640).
        assert_eq!(boxes[0].rect_px, [24.0, 32.0, 56.0, 48.0]);
        assert_eq!(boxes[1].kind, PlaneKind::Floor);
    }

    #[test]
    fn overlapping_boxes_of_a_class_are_suppressed() {
        let (w, h) = (40, 10);
        let plane = w * h;
        let mut center = vec![-10.0f32; 3 * plane];
        center[5 * w + 5] = 4.0;
        center[5 * w + 13] = 3.5; // 8 px away: a peak of its own
        let offset = vec![0.0f32; 2 * plane];
        let wh = vec![30.0f32; 2 * plane]; // boxes of 30: IoU well above 0.5
        assert_eq!(decode(&center, &offset, &wh, (w, h), (640, 360)).len(), 1);
    }

    /// One wall peak at feature (40, 45) with a box of 20 × 30 feature px, decoded for
    /// photos of three aspects: 16:9, 4:3 and portrait. The photo is stretched to 640×360,
    /// so x scales by width / 640 and y by height / 360, each on its own.
    #[test]
    fn boxes_scale_each_axis_by_its_own_factor() {
        let (w, h) = (160, 96);
        let plane = w * h;
        let mut center = vec![-10.0f32; 3 * plane];
        center[45 * w + 40] = 4.0;
        let offset = vec![0.0f32; 2 * plane];
        let mut wh = vec![20.0f32; 2 * plane];
        wh[plane..].iter_mut().for_each(|v| *v = 30.0);
        // In the 640×360 input: x 120..200, y 120..240.
        for ((pw, ph), expected) in [
            ((1280, 720), [240.0, 240.0, 400.0, 480.0]),
            ((1024, 768), [192.0, 256.0, 320.0, 512.0]),
            (
                (720, 1280),
                [135.0, 426.666_666_666_666_7, 225.0, 853.333_333_333_333_4],
            ),
        ] {
            let boxes = decode(&center, &offset, &wh, (w, h), (pw, ph));
            assert_eq!(boxes.len(), 1);
            for (got, want) in boxes[0].rect_px.iter().zip(expected) {
                assert!(
                    (got - want).abs() < 1e-9,
                    "{pw}×{ph}: {:?}",
                    boxes[0].rect_px
                );
            }
        }
    }
}
