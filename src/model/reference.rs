//! The authors' cached f1/f2 outputs of one room as read ([`crate::io::reference_cache`]
//! reads them; [`crate::infer::reference`] turns them into stage outputs).

use std::path::PathBuf;

use crate::geom::Pose;
use crate::model::{PlaneKind, Pointmap};

/// The pointmaps file's name.
pub const POINTMAPS_FILE: &str = "dust3r_output.npz";
/// The detections file's name.
pub const DETECTIONS_FILE: &str = "plane_detection.json";

/// One detected box of the NonCuboid detector, photo pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectionBox {
    /// Left, top, right, bottom (photo pixels, x1 < x2, y1 < y2).
    pub rect_px: [f64; 4],
    /// Detection score.
    pub score: f64,
    /// Wall, floor or ceiling (from the box's class).
    pub kind: PlaneKind,
}

/// One image's detections.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImageDetections {
    /// Walls, floors and ceilings, in the file's order (walls first, by centre x).
    pub boxes: Vec<DetectionBox>,
    /// `[lc, rc, lb, rb]` per pair of neighbouring walls (photo pixels); kept for reference,
    /// g1 finds adjacency from the regions.
    pub commons: Vec<[f64; 4]>,
    /// `[m, b, score]` per line, x = m·y + b (photo pixels).
    pub lines: Vec<[f64; 3]>,
}

/// A room's cached outputs.
#[derive(Clone, Debug)]
pub struct ReferenceCache {
    /// The folder read.
    pub dir: PathBuf,
    /// Per view: the world points (OpenCV axes) with confidence [`CONFIDENT`](crate::io::reference_cache::CONFIDENT) or 1.
    pub points_world: Vec<Pointmap>,
    /// Per view: camera to world.
    pub world_from_cam: Vec<Pose>,
    /// Per view: the detector's boxes.
    pub detections: Vec<ImageDetections>,
}
