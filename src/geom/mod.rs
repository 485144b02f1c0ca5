//! Geometry: planes, rigid and similarity transforms, pinhole intrinsics, robust plane
//! fitting and Procrustes alignment. All in `f64` (`glam::DVec3`), metres unless named.

mod camera;
mod fit;
mod labels;
mod plane;
mod pose;
mod procrustes;
mod raster;

pub use camera::{Intrinsics, plane_depth_at};
pub use fit::{
    RobustPlaneFit, RobustPlaneOptions, fit_plane_robust, fit_plane_weighted, in_plane_spread,
};
pub use labels::{LabelBox, LabelPlacer, segment_hits_box};
pub use plane::{Line3, Plane, intersect_three_planes};
pub use pose::{Pose, Sim3};
pub use procrustes::weighted_procrustes;
pub use raster::fill_polygon;
