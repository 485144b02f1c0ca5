//! COLMAP's text encoding: `cameras.txt`, `images.txt` (two lines an image), `points3D.txt`;
//! `#` comments; fields split on white space.

use std::fmt::Write as _;
use std::path::Path;

use glam::{DVec2, DVec3};

use super::{
    CameraModel, ColmapCamera, ColmapImage, ColmapModel, ColmapObservation, ColmapPoint,
    check_items, pose_of, quaternion_of,
};
use crate::{Error, Result};

/// The data lines of a COLMAP text file (comments and blank lines left out), numbered from
/// 1 as in an editor.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim_start().starts_with('#'))
}

fn field<T: std::str::FromStr>(
    path: &Path,
    line: usize,
    token: Option<&str>,
    what: &str,
) -> Result<T> {
    let token = token.ok_or_else(|| {
        Error::format(
            path,
            format!("line {line}: expected {what}, found the line's end"),
        )
    })?;
    token.parse().map_err(|_| {
        Error::format(
            path,
            format!("line {line}: expected {what}, found `{token}`"),
        )
    })
}

pub(super) fn parse_cameras_text(path: &Path, text: &str) -> Result<Vec<ColmapCamera>> {
    let mut cameras = Vec::new();
    for (line, content) in data_lines(text).filter(|(_, l)| !l.trim().is_empty()) {
        let mut t = content.split_whitespace();
        let id = field(path, line, t.next(), "CAMERA_ID")?;
        let name: String = field(path, line, t.next(), "MODEL")?;
        let model = CameraModel::by_name(&name).ok_or_else(|| {
            Error::format(path, format!("line {line}: unknown camera model `{name}`"))
        })?;
        let width = field(path, line, t.next(), "WIDTH")?;
        let height = field(path, line, t.next(), "HEIGHT")?;
        let params = t
            .map(|p| field(path, line, Some(p), "a parameter"))
            .collect::<Result<Vec<f64>>>()?;
        if params.len() != model.parameter_count {
            return Err(Error::format(
                path,
                format!(
                    "line {line}: a {name} camera has {} parameters, found {}",
                    model.parameter_count,
                    params.len()
                ),
            ));
        }
        check_items(path, cameras.len() as u64 + 1)?;
        cameras.push(ColmapCamera {
            id,
            model,
            width,
            height,
            params,
        });
    }
    Ok(cameras)
}

pub(super) fn parse_images_text(path: &Path, text: &str) -> Result<Vec<ColmapImage>> {
    // Two lines an image: the pose line, then its 2D points (an empty line when none).
    let mut lines = data_lines(text);
    let mut images = Vec::new();
    while let Some((line, content)) = lines.next() {
        if content.trim().is_empty() {
            continue;
        }
        let mut t = content.split_whitespace();
        let id = field(path, line, t.next(), "IMAGE_ID")?;
        let mut numbers = [0.0; 7];
        for (k, what) in ["QW", "QX", "QY", "QZ", "TX", "TY", "TZ"]
            .iter()
            .enumerate()
        {
            numbers[k] = field(path, line, t.next(), what)?;
        }
        let camera_id = field(path, line, t.next(), "CAMERA_ID")?;
        let name: String = field(path, line, t.next(), "NAME")?;
        let cam_from_world = pose_of(
            [numbers[0], numbers[1], numbers[2], numbers[3]],
            [numbers[4], numbers[5], numbers[6]],
        )
        .map_err(|e| Error::format(path, format!("line {line}, image {id}: {e}")))?;
        let mut observations = Vec::new();
        if let Some((points_line, points)) = lines.next() {
            let tokens: Vec<&str> = points.split_whitespace().collect();
            if !tokens.len().is_multiple_of(3) {
                return Err(Error::format(
                    path,
                    format!(
                        "line {points_line}: expected the 2D points of image {id} as X Y POINT3D_ID triples, found {} numbers",
                        tokens.len()
                    ),
                ));
            }
            for triple in tokens.chunks(3) {
                let x = field(path, points_line, Some(triple[0]), "X")?;
                let y = field(path, points_line, Some(triple[1]), "Y")?;
                let point: i64 = field(path, points_line, Some(triple[2]), "POINT3D_ID")?;
                observations.push(ColmapObservation {
                    pixel: DVec2::new(x, y),
                    point_id: u64::try_from(point).ok(),
                });
            }
        }
        check_items(path, images.len() as u64 + 1)?;
        images.push(ColmapImage {
            id,
            cam_from_world,
            camera_id,
            name,
            observations,
        });
    }
    Ok(images)
}

pub(super) fn parse_points_text(path: &Path, text: &str) -> Result<Vec<ColmapPoint>> {
    let mut points = Vec::new();
    for (line, content) in data_lines(text).filter(|(_, l)| !l.trim().is_empty()) {
        let mut t = content.split_whitespace();
        let id = field(path, line, t.next(), "POINT3D_ID")?;
        let mut position = [0.0; 3];
        for (k, what) in ["X", "Y", "Z"].iter().enumerate() {
            position[k] = field(path, line, t.next(), what)?;
        }
        let mut rgb = [0u8; 3];
        for (k, what) in ["R", "G", "B"].iter().enumerate() {
            rgb[k] = field(path, line, t.next(), what)?;
        }
        let error = field(path, line, t.next(), "ERROR")?;
        let rest: Vec<&str> = t.collect();
        if !rest.len().is_multiple_of(2) {
            return Err(Error::format(
                path,
                format!("line {line}: expected the track as IMAGE_ID POINT2D_IDX pairs"),
            ));
        }
        let track = rest
            .chunks(2)
            .map(|p| {
                Ok((
                    field(path, line, Some(p[0]), "IMAGE_ID")?,
                    field(path, line, Some(p[1]), "POINT2D_IDX")?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        check_items(path, points.len() as u64 + 1)?;
        points.push(ColmapPoint {
            id,
            position: DVec3::from_array(position),
            rgb,
            error,
            track,
        });
    }
    Ok(points)
}

pub(super) fn encode_text(model: &ColmapModel) -> Result<[Vec<u8>; 3]> {
    let mut cameras = String::from(
        "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n",
    );
    let _ = writeln!(cameras, "# Number of cameras: {}", model.cameras.len());
    for c in &model.cameras {
        let _ = write!(
            cameras,
            "{} {} {} {}",
            c.id, c.model.name, c.width, c.height
        );
        for p in &c.params {
            let _ = write!(cameras, " {p}");
        }
        cameras.push('\n');
    }
    let mut images = String::from(
        "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n",
    );
    let _ = writeln!(images, "# Number of images: {}", model.images.len());
    for image in &model.images {
        if image.name.is_empty() || image.name.chars().any(char::is_whitespace) {
            return Err(Error::Invalid(format!(
                "COLMAP text model: image {} is named `{}`; the text files cannot hold an empty \
                 name or one with spaces (write the binary model instead)",
                image.id, image.name
            )));
        }
        let (q, t) = quaternion_of(&image.cam_from_world);
        let _ = writeln!(
            images,
            "{} {} {} {} {} {} {} {} {} {}",
            image.id, q[0], q[1], q[2], q[3], t[0], t[1], t[2], image.camera_id, image.name
        );
        let observations: Vec<String> = image
            .observations
            .iter()
            .map(|o| {
                let id = o.point_id.map_or(-1, |p| p as i64);
                format!("{} {} {id}", o.pixel.x, o.pixel.y)
            })
            .collect();
        images.push_str(&observations.join(" "));
        images.push('\n');
    }
    let mut points = String::from(
        "# 3D point list with one line of data per point:\n#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n",
    );
    let _ = writeln!(points, "# Number of points: {}", model.points.len());
    for p in &model.points {
        let _ = write!(
            points,
            "{} {} {} {} {} {} {} {}",
            p.id, p.position.x, p.position.y, p.position.z, p.rgb[0], p.rgb[1], p.rgb[2], p.error
        );
        for (image, index) in &p.track {
            let _ = write!(points, " {image} {index}");
        }
        points.push('\n');
    }
    Ok([
        cameras.into_bytes(),
        images.into_bytes(),
        points.into_bytes(),
    ])
}
