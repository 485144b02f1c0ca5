//! The data that flows between the stages. Plain owned types, no behaviour beyond
//! accessors and validation, so io can read and write them and every stage can own them.

mod change;
mod edit;
mod graph;
mod layout;
mod network;
mod onnx_models;
mod opening;
mod options;
mod outline;
mod pointmap;
mod raster;
mod reference;
mod room;
mod wall_ref;

pub use change::{LayoutChange, describe_change, wall_ref_of};
pub use edit::{Edit, RegionKind, Surface};
pub use graph::{
    AUTO_COMPLETE_MAX_VIEWS, AUTO_NEIGHBOURS, AUTO_WINDOW, GraphChoice, PairGraph, WEAK_SIMILARITY,
    WeakView, check_connected, keyframes,
};
#[cfg(test)]
pub(crate) use layout::test_rooms;
pub use layout::{
    Clusters, FittedPlane, Layout, LayoutJunction, LayoutLine, LayoutPlane, MergeMethod,
    Orientation, RegionRef, RejectedRegion, SegmentSteps, UnseenWall, ViewPlanes, WallGeometry,
    WallSegment,
};
pub use network::{NETWORK_LONG_EDGE, NetworkGeometry, REFERENCE_PHOTO_SIZE};
pub use onnx_models::{
    ExecutionProvider, ModelConfig, OnnxModels, OnnxOptions, PointmapModelFiles, RuntimeChoice,
};
pub use opening::{DoorSwing, LayoutOpening, Opening, OpeningKind, TruthOpening};
pub use options::{Backend, DetectorSource, NoiseProfile, OracleOptions, PoseSource, RunOptions};
pub use outline::{Measurements, Outline, outline_of_walls};
pub use pointmap::{
    AlignedScene, FOCAL_PRIOR_TOLERANCE, FocalSource, MIN_CONFIDENCE, PairPrediction, PlaneRegion,
    Pointmap, ViewDetections,
};
pub use raster::{DepthMap, NO_PLANE, PlaneLabels};
pub use reference::{
    DETECTIONS_FILE, DetectionBox, ImageDetections, POINTMAPS_FILE, ReferenceCache,
};
pub use room::{
    FocalPrior, FocalPriorKind, KnownCamera, PlaneKind, RoomGroundTruth, RoomInput, RoomPlane,
    Scale, TruthRoom, View, ViewGroundTruth, ViewPlane, WallEnds,
};
pub use wall_ref::{WallEnd, WallRef};
