//! RealEstate10K camera files (`run --poses realestate10k:FILE`): one clip's cameras, one
//! line a frame, as the dataset ships them (and the paper's in-the-wild results use).
//!
//! The first line is the clip's video address; every later line is `timestamp fx fy cx cy
//! k1 k2 p00 p01 … p23`: the frame's timestamp (microseconds), its intrinsics normalised
//! by the frame's width (`fx`, `cx`) and height (`fy`, `cy`), two distortion terms the
//! dataset leaves at 0, and its 3 × 4 `cam_from_world` row by row, in OpenCV camera axes
//! (x right, y down, z forward). Frames are matched to photos named after their
//! timestamp (`53387000.png`, as the dataset's frame extractors write them).

use std::path::Path;

use crate::geom::{Intrinsics, Pose};
use crate::model::{KnownCamera, RoomInput};
use crate::{Error, Result};

/// One frame's camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipFrame {
    /// Microseconds from the clip's start.
    pub timestamp_us: u64,
    /// `fx, fy, cx, cy` over the frame's width, height, width, height.
    pub normalised_intrinsics: [f64; 4],
    /// World to camera (OpenCV axes).
    pub cam_from_world: Pose,
}

/// A clip's camera file.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipCameras {
    /// The first line: where the video is.
    pub video: String,
    /// The frames in file order.
    pub frames: Vec<ClipFrame>,
}

/// Parses a camera file's text (from `path`, which errors name with the line).
pub fn parse_cameras(path: &Path, text: &str) -> Result<ClipCameras> {
    let mut lines = text.lines().enumerate();
    let video = lines
        .next()
        .map(|(_, l)| l.trim().to_owned())
        .ok_or_else(|| {
            Error::format(
                path,
                "empty: expected the video address, then one line a frame",
            )
        })?;
    let mut frames = Vec::new();
    for (index, line) in lines {
        let number = index + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 19 {
            return Err(Error::format(
                path,
                format!(
                    "line {number}: expected 19 numbers (timestamp, fx fy cx cy, 2 distortion terms, a 3×4 pose), found {}",
                    fields.len()
                ),
            ));
        }
        let timestamp_us = fields[0].parse::<u64>().map_err(|_| {
            Error::format(
                path,
                format!(
                    "line {number}: the timestamp `{}` is not a whole number",
                    fields[0]
                ),
            )
        })?;
        let values = fields[1..]
            .iter()
            .map(|f| f.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| {
                Error::format(path, format!("line {number}: expected finite numbers"))
            })?;
        let normalised_intrinsics = [values[0], values[1], values[2], values[3]];
        if normalised_intrinsics[..2].iter().any(|&f| f <= 0.0) {
            return Err(Error::format(
                path,
                format!("line {number}: a focal length is not positive"),
            ));
        }
        let p = &values[6..];
        let mut rows = [[0.0, 0.0, 0.0, 1.0]; 4];
        for (r, row) in rows.iter_mut().take(3).enumerate() {
            row.copy_from_slice(&p[4 * r..4 * r + 4]);
        }
        let cam_from_world = Pose::from_rows(&rows)
            .map_err(|e| Error::format(path, format!("line {number}: {e}")))?;
        frames.push(ClipFrame {
            timestamp_us,
            normalised_intrinsics,
            cam_from_world,
        });
    }
    super::limits::check_count(path, "frames", frames.len(), 1_000_000)?;
    Ok(ClipCameras { video, frames })
}

/// Reads a camera file.
pub fn read_cameras(path: &Path) -> Result<ClipCameras> {
    let bytes = super::read_file(path)?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| Error::format(path, format!("not UTF-8 text: {e}")))?;
    parse_cameras(path, text)
}

/// Sets every view's known camera from `clip` (read from `path`, which errors name): the
/// frame whose timestamp is the photo's name, its intrinsics scaled to the photo. A photo
/// with no frame is an error naming it; frames without a photo are left out. Returns how
/// many frames were used.
pub fn attach_known_cameras(
    room: &mut RoomInput,
    clip: &ClipCameras,
    path: &Path,
) -> Result<usize> {
    for view in &mut room.views {
        let timestamp = view.name.parse::<u64>().ok();
        let frame = clip
            .frames
            .iter()
            .find(|f| Some(f.timestamp_us) == timestamp)
            .ok_or_else(|| {
                Error::format(
                    path,
                    format!(
                        "no frame for photo `{}`: photos are matched to frames by name = timestamp (e.g. {}.png)",
                        view.name,
                        clip.frames.first().map_or(0, |f| f.timestamp_us)
                    ),
                )
            })?;
        let (width, height) = view.image.dimensions();
        let [fx, fy, cx, cy] = frame.normalised_intrinsics;
        let intrinsics = Intrinsics {
            width,
            height,
            fx: fx * width as f64,
            fy: fy * height as f64,
            cx: cx * width as f64,
            cy: cy * height as f64,
        };
        intrinsics
            .validate()
            .map_err(|e| Error::format(path, format!("frame {}: {e}", frame.timestamp_us)))?;
        view.known_camera = Some(KnownCamera {
            world_from_cam: frame.cam_from_world.inverse(),
            intrinsics,
        });
    }
    Ok(room.views.len())
}

/// A camera file's line for a frame (what the dataset writes): for tests and for tools
/// that hand cameras over in this format.
pub fn frame_line(frame: &ClipFrame) -> String {
    let rows = frame.cam_from_world.to_rows();
    let [fx, fy, cx, cy] = frame.normalised_intrinsics;
    let pose: Vec<String> = rows[..3].iter().flatten().map(|v| v.to_string()).collect();
    format!(
        "{} {fx} {fy} {cx} {cy} 0 0 {}",
        frame.timestamp_us,
        pose.join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_line_reads_as_the_dataset_defines_it() {
        // A camera 2 m along world z looking back at the origin: cam_from_world rotates
        // world z to −z and x to −x (a half turn about y) and moves the origin to z = 2.
        let text = "https://www.youtube.com/watch?v=x\n\
                    53387000 0.5 0.9 0.5 0.5 0 0 -1 0 0 0 0 1 0 0 0 0 -1 2\n";
        let clip = parse_cameras(Path::new("c.txt"), text).unwrap();
        assert_eq!(clip.video, "https://www.youtube.com/watch?v=x");
        let frame = clip.frames[0];
        assert_eq!(frame.timestamp_us, 53_387_000);
        let centre = frame.cam_from_world.inverse().translation;
        assert!(
            centre.distance(DVec3::new(0.0, 0.0, 2.0)) < 1e-12,
            "{centre}"
        );
        let forward = frame.cam_from_world.inverse().rotation * DVec3::Z;
        assert!(forward.distance(-DVec3::Z) < 1e-12);
        assert_eq!(frame_line(&frame).split(' ').count(), 19);
        // A 640×360 photo: fx = 0.5·640, fy = 0.9·360.
        let mut room = RoomInput {
            name: "clip".into(),
            source: None,
            views: vec![crate::model::View {
                name: "53387000".into(),
                image: image::RgbImage::new(640, 360),
                file: None,
                intrinsics: None,
                ground_truth: None,
                focal_prior: None,
                known_camera: None,
                sensor_depth: None,
            }],
            ground_truth: None,
        };
        attach_known_cameras(&mut room, &clip, Path::new("c.txt")).unwrap();
        let k = room.views[0].known_camera.unwrap().intrinsics;
        assert_eq!((k.fx, k.fy, k.cx, k.cy), (320.0, 324.0, 320.0, 180.0));
        room.views[0].name = "1000".into();
        let e = attach_known_cameras(&mut room, &clip, Path::new("c.txt")).unwrap_err();
        assert!(e.to_string().contains("no frame for photo `1000`"), "{e}");
    }

    #[test]
    fn bad_lines_are_refused_with_their_number() {
        let path = Path::new("c.txt");
        let e = parse_cameras(path, "v\n1 0.5 0.5 0.5 0.5 0 0 1 0 0 0\n").unwrap_err();
        assert!(e.to_string().contains("line 2: expected 19 numbers"), "{e}");
        let e =
            parse_cameras(path, "v\n1 0.5 0.5 0.5 0.5 0 0 2 0 0 0 0 1 0 0 0 0 1 0\n").unwrap_err();
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("rotation"),
            "{e}"
        );
        assert!(parse_cameras(path, "").is_err());
    }
}
