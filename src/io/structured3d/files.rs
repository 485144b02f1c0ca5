//! The Structured3D files as they are on disk (millimetres, the dataset's own axes), and
//! the conversions of `camera_pose.txt` to our conventions.

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::geom::{Intrinsics, Pose};
use crate::{Error, Result};

/// `annotation_3d.json` of a scene: world frame, millimetres, z up.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Annotation3d {
    /// 3D corners.
    #[serde(default)]
    pub junctions: Vec<Junction3d>,
    /// 3D lines.
    #[serde(default)]
    pub lines: Vec<Line3dRecord>,
    /// All planes of the scene (every room's).
    pub planes: Vec<AnnotationPlane>,
    /// Rooms, doors and windows, each with the ids of its planes.
    pub semantics: Vec<Semantic>,
    /// Plane/line incidence, kept as it is in the file.
    #[serde(rename = "planeLineMatrix", default)]
    pub plane_line_matrix: serde_json::Value,
    /// Line/junction incidence, kept as it is in the file.
    #[serde(rename = "lineJunctionMatrix", default)]
    pub line_junction_matrix: serde_json::Value,
    /// Cuboid annotations, kept as they are.
    #[serde(default)]
    pub cuboids: serde_json::Value,
    /// Manhattan-world annotations, kept as they are.
    #[serde(default)]
    pub manhattan: serde_json::Value,
}

/// A 3D junction (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Junction3d {
    /// Junction id.
    #[serde(rename = "ID")]
    pub id: u32,
    /// Position, world frame, mm.
    pub coordinate: [f64; 3],
}

/// A 3D line (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Line3dRecord {
    /// Line id.
    #[serde(rename = "ID")]
    pub id: u32,
    /// A point on the line, world frame, mm.
    pub point: [f64; 3],
    /// Unit direction.
    pub direction: [f64; 3],
}

/// A plane of `annotation_3d.json`: `normal · x + offset = 0`, world, mm, normal towards
/// the empty space.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AnnotationPlane {
    /// Plane id.
    #[serde(rename = "ID")]
    pub id: u32,
    /// `wall`, `floor` or `ceiling`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Normal, world frame.
    pub normal: [f64; 3],
    /// Offset in mm.
    pub offset: f64,
}

/// A semantic entity: a room (its `ID` is the room folder's name), a door or a window.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Semantic {
    /// Entity id.
    #[serde(rename = "ID")]
    pub id: i64,
    /// Room type (`living room`, …), `door` or `window`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The entity's plane ids.
    #[serde(rename = "planeID")]
    pub plane_ids: Vec<u32>,
}

/// A view's `layout.json`: 2D junctions and the layout planes with polygon masks.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LayoutJson {
    /// 2D junctions (pixel coordinates), referenced by index from the masks.
    pub junctions: Vec<LayoutJunction>,
    /// The layout planes as this view sees them.
    pub planes: Vec<LayoutPlane>,
}

/// A 2D junction of `layout.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LayoutJunction {
    /// The 3D junction it is the image of, or `null`.
    #[serde(rename = "ID")]
    pub id: Option<i64>,
    /// Continuous pixel coordinates `[u, v]` (integers in the original dataset).
    pub coordinate: [f64; 2],
    /// Whether the junction is visible.
    #[serde(default = "default_true")]
    pub isvisible: bool,
}

fn default_true() -> bool {
    true
}

/// A plane of `layout.json`: camera frame of Structured3D (x right, y up, z forward),
/// offset in mm, masks as lists of polygons of junction indices.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LayoutPlane {
    /// The 3D plane id (`annotation_3d.json` `planes[].ID`), if any.
    #[serde(rename = "ID")]
    pub id: Option<u32>,
    /// Visible region: polygons of indices into `junctions`.
    pub visible_mask: Vec<Vec<usize>>,
    /// Region ignoring occlusion: polygons of indices into `junctions`.
    #[serde(default)]
    pub amodal_mask: Vec<Vec<usize>>,
    /// Normal, Structured3D camera frame (y up).
    pub normal: [f64; 3],
    /// Offset in mm.
    pub offset: f64,
    /// `wall`, `floor` or `ceiling`.
    #[serde(rename = "type")]
    pub kind: String,
}

/// `camera_pose.txt`: `vx vy vz tx ty tz ux uy uz xfov yfov 1` — eye (mm), view
/// direction, up vector, half-angle fields of view (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// Camera centre, world frame, mm.
    pub eye_mm: DVec3,
    /// Viewing direction (any length > 0).
    pub view_direction: DVec3,
    /// Up vector (any length > 0, not parallel to the view direction).
    pub up: DVec3,
    /// Half the horizontal field of view, radians.
    pub half_fov_x_rad: f64,
    /// Half the vertical field of view, radians.
    pub half_fov_y_rad: f64,
}

impl CameraPose {
    /// Parses the text of a `camera_pose.txt`; the error says what was expected.
    ///
    /// ```
    /// use roomlayout::io::structured3d::CameraPose;
    ///
    /// // Eye 1.5 m up, looking along +y with z up; half fovs giving fx = fy = 762 at 1280×720.
    /// let text = "0 0 1500 0 1 0 0 0 1 0.698598 0.441358 1";
    /// let pose = CameraPose::parse(text).unwrap();
    /// let k = pose.intrinsics(1280, 720).unwrap();
    /// assert!((k.fx - 762.0).abs() < 0.1);
    /// let world_from_cam = pose.world_from_cam();
    /// // The OpenCV optical axis (camera z) is the view direction; camera y points down.
    /// assert_eq!(world_from_cam.rotation.z_axis, glam::DVec3::Y);
    /// assert_eq!(world_from_cam.rotation.y_axis, glam::DVec3::NEG_Z);
    /// assert!(CameraPose::parse("1 2 3").is_err());
    /// ```
    pub fn parse(text: &str) -> std::result::Result<CameraPose, String> {
        let mut values = Vec::with_capacity(12);
        for token in text.split_whitespace() {
            let value: f64 = token
                .parse()
                .map_err(|_| format!("`{token}` is not a number"))?;
            if !value.is_finite() {
                return Err(format!("`{token}` is not a finite number"));
            }
            values.push(value);
        }
        if values.len() != 11 && values.len() != 12 {
            return Err(format!(
                "expected 12 numbers `vx vy vz tx ty tz ux uy uz xfov yfov 1` (eye in mm, view direction, up, half-angle fields of view in radians), found {}",
                values.len()
            ));
        }
        let pose = CameraPose {
            eye_mm: DVec3::new(values[0], values[1], values[2]),
            view_direction: DVec3::new(values[3], values[4], values[5]),
            up: DVec3::new(values[6], values[7], values[8]),
            half_fov_x_rad: values[9],
            half_fov_y_rad: values[10],
        };
        pose.validate()?;
        Ok(pose)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let w = self.view_direction.normalize_or_zero();
        if w == DVec3::ZERO {
            return Err("the view direction is zero".into());
        }
        if w.cross(self.up.normalize_or_zero()).length() < 1e-6 {
            return Err("the up vector is zero or parallel to the view direction".into());
        }
        for (name, fov) in [("xfov", self.half_fov_x_rad), ("yfov", self.half_fov_y_rad)] {
            if !(fov > 0.0 && fov < std::f64::consts::FRAC_PI_2) {
                return Err(format!(
                    "{name} = {fov} is not a half-angle field of view in (0, π/2) radians"
                ));
            }
        }
        Ok(())
    }

    /// The file's one line (full precision).
    pub fn to_line(&self) -> String {
        let values = [
            self.eye_mm.x,
            self.eye_mm.y,
            self.eye_mm.z,
            self.view_direction.x,
            self.view_direction.y,
            self.view_direction.z,
            self.up.x,
            self.up.y,
            self.up.z,
            self.half_fov_x_rad,
            self.half_fov_y_rad,
            1.0,
        ];
        let mut line = values.map(|v| v.to_string()).join(" ");
        line.push('\n');
        line
    }

    /// Intrinsics for an image of `width × height`: `fx = (W/2)/tan(xfov)`,
    /// `fy = (H/2)/tan(yfov)`, principal point at the image centre.
    pub fn intrinsics(&self, width: u32, height: u32) -> Result<Intrinsics> {
        Intrinsics::centred(
            width,
            height,
            width as f64 / 2.0 / self.half_fov_x_rad.tan(),
            height as f64 / 2.0 / self.half_fov_y_rad.tan(),
        )
    }

    /// Camera (OpenCV axes) to world, metres. Structured3D's rotation has rows
    /// `u = w × up`, `v = −(w × u)`, `w = view direction` (camera y up); OpenCV's y is `−v`.
    pub fn world_from_cam(&self) -> Pose {
        let w = self.view_direction.normalize();
        let u = w.cross(self.up).normalize();
        let down = w.cross(u);
        Pose::new(DMat3::from_cols(u, down, w), self.eye_mm / 1000.0)
    }

    /// The `camera_pose.txt` of a camera with the given pose (metres, OpenCV axes) and
    /// intrinsics (principal point assumed centred).
    pub fn from_world_from_cam(world_from_cam: &Pose, intrinsics: &Intrinsics) -> CameraPose {
        let r = world_from_cam.rotation;
        CameraPose {
            eye_mm: world_from_cam.translation * 1000.0,
            view_direction: r.z_axis,
            up: -r.y_axis,
            half_fov_x_rad: (intrinsics.width as f64 / 2.0 / intrinsics.fx).atan(),
            half_fov_y_rad: (intrinsics.height as f64 / 2.0 / intrinsics.fy).atan(),
        }
    }
}

/// Converts a direction from Structured3D's camera axes (y up) to OpenCV's (y down).
pub fn s3d_cam_to_opencv(v: DVec3) -> DVec3 {
    DVec3::new(v.x, -v.y, v.z)
}

/// Parses a plane type of a file, naming the file and the plane in the error.
pub(crate) fn parse_kind(
    kind: &str,
    path: &std::path::Path,
    what: &str,
) -> Result<crate::model::PlaneKind> {
    crate::model::PlaneKind::parse(kind).ok_or_else(|| {
        Error::format(
            path,
            format!("{what}: type `{kind}` is not one of wall, floor, ceiling"),
        )
    })
}

/// Parses the bytes of a `camera_pose.txt` (the content of the file at `path`, which names
/// it in errors): UTF-8 text of one line of nine or ten numbers.
pub fn parse_camera_pose(path: &std::path::Path, bytes: &[u8]) -> Result<CameraPose> {
    let text = std::str::from_utf8(bytes).map_err(|_| Error::format(path, "not UTF-8 text"))?;
    CameraPose::parse(text).map_err(|message| Error::format(path, message))
}

/// Parses the bytes of an `annotation_3d.json` (the content of the file at `path`, which
/// names it in errors), refusing more planes, semantics, junctions or lines than
/// [`limits`](crate::io::limits) allows.
pub fn parse_annotation(path: &std::path::Path, bytes: &[u8]) -> Result<Annotation3d> {
    use crate::io::limits::{MAX_PLANES, check_count};
    let annotation: Annotation3d = crate::io::parse_json(path, bytes)?;
    check_count(path, "planes", annotation.planes.len(), MAX_PLANES)?;
    check_count(path, "semantics", annotation.semantics.len(), MAX_PLANES)?;
    check_count(
        path,
        "junctions",
        annotation.junctions.len(),
        10 * MAX_PLANES,
    )?;
    check_count(path, "lines", annotation.lines.len(), 10 * MAX_PLANES)?;
    Ok(annotation)
}

/// Parses the bytes of a view's `layout.json` (the content of the file at `path`, which
/// names it in errors), refusing more planes or junctions than
/// [`limits`](crate::io::limits) allows.
pub fn parse_view_layout(path: &std::path::Path, bytes: &[u8]) -> Result<LayoutJson> {
    use crate::io::limits::{MAX_PLANES, check_count};
    let layout: LayoutJson = crate::io::parse_json(path, bytes)?;
    check_count(path, "planes", layout.planes.len(), MAX_PLANES)?;
    check_count(path, "junctions", layout.junctions.len(), 10 * MAX_PLANES)?;
    Ok(layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_pose_line_to_k_and_world_from_cam_by_hand() {
        // Eye at (1 m, 2 m, 1.5 m) looking along +y with z up; half fovs atan(640/762)
        // and atan(360/762) give fx = fy = 762.
        let line = format!(
            "1000 2000 1500 0 1 0 0 0 1 {} {} 1",
            (640.0f64 / 762.0).atan(),
            (360.0f64 / 762.0).atan()
        );
        let pose = CameraPose::parse(&line).unwrap();
        let k = pose.intrinsics(1280, 720).unwrap();
        assert!((k.fx - 762.0).abs() < 1e-9 && (k.fy - 762.0).abs() < 1e-9);
        assert_eq!((k.cx, k.cy), (640.0, 360.0));
        let world_from_cam = pose.world_from_cam();
        // OpenCV x (right) = world +x, y (down) = world −z, z (forward) = world +y.
        let r = world_from_cam.rotation;
        assert!((r.x_axis - DVec3::X).length() < 1e-12);
        assert!((r.y_axis - DVec3::NEG_Z).length() < 1e-12);
        assert!((r.z_axis - DVec3::Y).length() < 1e-12);
        assert!((world_from_cam.translation - DVec3::new(1.0, 2.0, 1.5)).length() < 1e-12);
        // A point 3 m ahead and 0.5 m below the eye projects below the image centre.
        let cam = world_from_cam
            .inverse()
            .transform_point(DVec3::new(1.0, 5.0, 1.0));
        assert!((cam - DVec3::new(0.0, 0.5, 3.0)).length() < 1e-12);
        let pixel = k.project(cam).unwrap();
        assert!((pixel.y - (360.0 + 762.0 * 0.5 / 3.0)).abs() < 1e-9);
        // And back to the same line.
        let again = CameraPose::from_world_from_cam(&world_from_cam, &k);
        let reparsed = CameraPose::parse(&again.to_line()).unwrap();
        assert!(
            (reparsed.world_from_cam().translation - world_from_cam.translation).length() < 1e-12
        );
        assert!(
            reparsed
                .world_from_cam()
                .rotation_angle_deg_to(&world_from_cam)
                < 1e-6
        );
    }

    #[test]
    fn malformed_camera_pose_lines_are_explained() {
        assert!(
            CameraPose::parse("1 2 3")
                .unwrap_err()
                .contains("expected 12 numbers")
        );
        assert!(
            CameraPose::parse("1 2 3 0 1 0 0 0 1 0.7 0.4 x")
                .unwrap_err()
                .contains("`x`")
        );
        assert!(
            CameraPose::parse("1 2 3 0 0 0 0 0 1 0.7 0.4 1")
                .unwrap_err()
                .contains("view direction")
        );
        assert!(
            CameraPose::parse("1 2 3 0 0 1 0 0 1 0.7 0.4 1")
                .unwrap_err()
                .contains("parallel")
        );
        assert!(
            CameraPose::parse("1 2 3 0 1 0 0 0 1 2.0 0.4 1")
                .unwrap_err()
                .contains("xfov")
        );
        assert!(CameraPose::parse("1 2 3 0 1 0 0 0 1 0.7 NaN 1").is_err());
    }
}
